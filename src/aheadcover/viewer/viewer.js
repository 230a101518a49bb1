// aheadcover view: the glue between a run's data and plotly.js (the time slider, the play
// button, the cell layer, the panel). The data is the JSON of the script element "run-data", its
// arrays base64 binary. Everything the page shows at time t is in window.aheadcoverView,
// which the browser tests read.
(function () {
  'use strict';
  const D = JSON.parse(document.getElementById('run-data').textContent);
  const M = D.meta;
  const TYPES = { float64: Float64Array, float32: Float32Array, int32: Int32Array, uint8: Uint8Array };
  const COLOURS = {
    seen: [0, 158, 115], late: [230, 159, 0], never: [213, 94, 0], pending: [221, 221, 221],
  };
  const UAV_COLOURS = ['#0072B2', '#CC79A7', '#56B4E9', '#882255', '#332288', '#117733'];
  const GV_COLOUR = '#000000';
  const DEADLINE_COLOUR = '#D55E00';
  const gd = document.getElementById('plot');
  const panel = document.getElementById('panel');
  const slider = document.getElementById('time');
  const label = document.getElementById('tlabel');
  const playButton = document.getElementById('play');
  const rateSelect = document.getElementById('rate');
  const view = { ready: false, kind: D.kind, lonlat: D.lonlat, errors: [], frames: 0 };
  window.aheadcoverView = view;

  function arr(name) {
    const a = D.arrays[name];
    if (!a) return null;
    const bin = atob(a.b64);
    const bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    const out = new TYPES[a.dtype](bytes.buffer);
    out.cols = a.shape.length > 1 ? a.shape[1] : 1;
    out.rows = a.shape[0];
    return out;
  }
  function column(a, j) {
    const out = new Array(a.rows);
    for (let i = 0; i < a.rows; i++) out[i] = a[i * a.cols + j];
    return out;
  }
  function nanToNull(v) { return Number.isFinite(v) ? v : null; }
  function thin(a, cols, n) {  // every k-th row of (x, y) columns, for drawing only
    const k = Math.max(1, Math.ceil(a.rows / n));
    const x = [], y = [];
    for (let i = 0; i < a.rows; i += k) {
      x.push(nanToNull(a[i * a.cols + cols[0]])); y.push(nanToNull(a[i * a.cols + cols[1]]));
    }
    return [x, y];
  }
  // index of the last row with time <= t in a rows array whose column 0 is time (-1: none)
  function lastAtOrBefore(a, t) {
    let lo = 0, hi = a.rows;
    while (lo < hi) { const mid = (lo + hi) >> 1; if (a[mid * a.cols] <= t) lo = mid + 1; else hi = mid; }
    return lo - 1;
  }
  function upperBound(sorted, t) {  // number of values <= t
    let lo = 0, hi = sorted.length;
    while (lo < hi) { const mid = (lo + hi) >> 1; if (sorted[mid] <= t) lo = mid + 1; else hi = mid; }
    return lo;
  }
  function interpRow(a, t) {  // linear interpolation of every column of a time-rows array
    const i = lastAtOrBefore(a, t);
    const c = a.cols, out = new Array(c - 1);
    if (i < 0 || i >= a.rows - 1) {
      const r = Math.min(Math.max(i, 0), a.rows - 1);
      for (let j = 1; j < c; j++) out[j - 1] = a[r * c + j];
      return out;
    }
    const t0 = a[i * c], t1 = a[(i + 1) * c];
    const u = t1 > t0 ? (t - t0) / (t1 - t0) : 1;
    for (let j = 1; j < c; j++) {
      const v0 = a[i * c + j], v1 = a[(i + 1) * c + j];
      out[j - 1] = Number.isFinite(v0) && Number.isFinite(v1) ? v0 + u * (v1 - v0) : (u < 1 ? v0 : v1);
    }
    return out;
  }
  function fmt(v, d) { return Number.isFinite(v) ? v.toFixed(d) : '–'; }
  function axes() {
    const s = D.scale;
    const unit = D.lonlat ? ['longitude [°]', 'latitude [°]'] : ['x [m]', 'y [m]'];
    return {
      xaxis: { title: { text: unit[0] }, zeroline: false, showgrid: false, constrain: 'domain' },
      yaxis: { title: { text: unit[1] }, zeroline: false, showgrid: false,
               scaleanchor: 'x', scaleratio: s[0] / s[1] },
      margin: { l: 70, r: 10, t: 40, b: 50 }, showlegend: true,
      legend: { orientation: 'h', x: 0, y: 1.01, yanchor: 'bottom' }, hovermode: 'closest',
      plot_bgcolor: D.lonlat ? '#f4f1ea' : '#ffffff', uirevision: 'keep',
    };
  }
  // Move only the given traces: Plotly.animate without a redraw skips the full replot that
  // Plotly.restyle does (35-45 ms on a 2 km run; this takes under 1 ms).
  function redrawTraces(xs, ys, indices) {
    return Plotly.animate(gd, { data: xs.map((x, i) => ({ x, y: ys[i] })), traces: indices },
                          { transition: { duration: 0 }, frame: { duration: 0, redraw: false },
                            mode: 'immediate' });
  }
  function toPixel(x, y) {  // data coordinates -> page pixels (for the tests' screenshots)
    const fl = gd._fullLayout, r = gd.getBoundingClientRect();
    return [r.left + fl.xaxis._offset + fl.xaxis.l2p(x), r.top + fl.yaxis._offset + fl.yaxis.l2p(y)];
  }
  view.toPixel = toPixel;

  // ------------------------------------------------------------------ map tiles (online only)
  function tileImages(x0, y0, x1, y1) {
    const lat2y = (lat) => (1 - Math.log(Math.tan(lat * Math.PI / 180) + 1 / Math.cos(lat * Math.PI / 180)) / Math.PI) / 2;
    const y2lat = (v) => Math.atan(Math.sinh(Math.PI * (1 - 2 * v))) * 180 / Math.PI;
    let z = 19;
    for (; z > 1; z--) {
      const n = 2 ** z;
      const tx = Math.floor((x1 + 180) / 360 * n) - Math.floor((x0 + 180) / 360 * n) + 1;
      const ty = Math.floor(lat2y(y0) * n) - Math.floor(lat2y(y1) * n) + 1;
      if (tx * ty <= 36) break;
    }
    const n = 2 ** z, images = [];
    for (let tx = Math.floor((x0 + 180) / 360 * n); tx <= Math.floor((x1 + 180) / 360 * n); tx++) {
      for (let ty = Math.floor(lat2y(y1) * n); ty <= Math.floor(lat2y(y0) * n); ty++) {
        const lonW = tx / n * 360 - 180, latN = y2lat(ty / n), latS = y2lat((ty + 1) / n);
        images.push({ source: D.tiles.replace('{z}', z).replace('{x}', tx).replace('{y}', ty),
                      xref: 'x', yref: 'y', x: lonW, y: latN, sizex: 360 / n, sizey: latN - latS,
                      sizing: 'stretch', layer: 'below' });
      }
    }
    return images;
  }

  // A map background of a WGS84 run: only when a tile URL is given and the browser is online,
  // and only once one tile has loaded (navigator.onLine is true on a LAN without internet);
  // otherwise the plain background stays. The tiles go under the other images.
  view.tiles = 0;
  function addTiles(x0, y0, x1, y1, onShown) {
    if (!D.lonlat || !D.tiles || !navigator.onLine || !(x1 > x0) || !(y1 > y0)) return;
    const images = tileImages(x0, y0, x1, y1);
    if (!images.length) return;
    const probe = new Image();
    probe.onload = () => {
      const kept = (gd.layout.images || []).map((im) => Object.assign({}, im, { opacity: 0.65 }));
      Plotly.relayout(gd, { images: images.concat(kept) });
      view.tiles = images.length;
      const credit = document.getElementById('notes');
      credit.textContent += (credit.textContent ? ' · ' : '') + 'map tiles: ' + D.tiles.split('/')[2] +
        (D.tiles.includes('openstreetmap') ? ' © OpenStreetMap contributors' : '');
      if (onShown) onShown(images.length);
    };
    probe.src = images[0].source;
  }

  // ------------------------------------------------------------------ time controls
  let tEnd = 1, current = 0, playing = false, lastStamp = null, render = null;
  const RATES = [1, 5, 10, 30, 100, 300];
  function setupControls(end, onTime, unitLabel) {
    tEnd = end > 0 ? end : 1;
    render = onTime;
    const auto = tEnd / 30;  // the whole run in about 30 s
    let best = RATES[0];
    for (const r of RATES) if (Math.abs(Math.log(r / auto)) < Math.abs(Math.log(best / auto))) best = r;
    for (const r of RATES) {
      const o = document.createElement('option');
      o.value = r; o.textContent = r + '×'; if (r === best) o.selected = true;
      rateSelect.appendChild(o);
    }
    slider.addEventListener('input', () => setTime(slider.value / 1000 * tEnd, true));
    playButton.addEventListener('click', () => (playing ? pause() : play()));
    document.addEventListener('keydown', (e) => {
      if (e.code === 'Space' && e.target.tagName !== 'SELECT') { e.preventDefault(); playing ? pause() : play(); }
    });
    label.dataset.unit = unitLabel;
  }
  function setTime(t, fromSlider) {
    current = Math.min(Math.max(Number(t), 0), tEnd);
    if (!fromSlider) slider.value = Math.round(current / tEnd * 1000);
    render(current);
    view.frames += 1;
  }
  function step(stamp) {
    if (!playing) return;
    if (lastStamp !== null) {
      const next = current + (stamp - lastStamp) / 1000 * Number(rateSelect.value);
      setTime(next >= tEnd ? tEnd : next, false);
      if (next >= tEnd) { pause(); return; }
    }
    lastStamp = stamp;
    requestAnimationFrame(step);
  }
  function play() {
    if (current >= tEnd) setTime(0, false);
    playing = true; lastStamp = null; playButton.innerHTML = '&#10074;&#10074;';
    requestAnimationFrame(step);
  }
  function pause() { playing = false; playButton.innerHTML = '&#9654;'; }
  view.setTime = (t) => { setTime(t, false); return view.state; };
  view.play = play;
  view.pause = pause;

  // ------------------------------------------------------------------ known-route runs
  function knownView() {
    const L = M.layer;
    const order = arr('layer_t'), final = arr('layer_final'), pixel = arr('layer_pixel');
    const slack = arr('layer_slack');
    const n = order.length;
    const seenPrefix = new Int32Array(n + 1), latePrefix = new Int32Array(n + 1);
    const minSlack = new Float64Array(n + 1);
    minSlack[0] = Infinity;
    for (let i = 0; i < n; i++) {
      seenPrefix[i + 1] = seenPrefix[i] + (final[i] === 0 ? 1 : 0);
      latePrefix[i + 1] = latePrefix[i] + (final[i] === 1 ? 1 : 0);
      minSlack[i + 1] = Math.min(minSlack[i], final[i] === 0 ? slack[i] : Infinity);
    }
    const canvas = document.createElement('canvas');
    canvas.width = L.nx; canvas.height = L.ny;
    const ctx = canvas.getContext('2d');
    const img = ctx.createImageData(L.nx, L.ny);
    const px = img.data;
    const canvasIndex = new Int32Array(n);
    for (let i = 0; i < n; i++) {
      const p = pixel[i], row = Math.floor(p / L.nx), col = p - row * L.nx;
      canvasIndex[i] = ((L.ny - 1 - row) * L.nx + col) * 4;
    }
    const finalColour = [COLOURS.seen, COLOURS.late, COLOURS.never];
    function paint(i, c) { const q = canvasIndex[i]; px[q] = c[0]; px[q + 1] = c[1]; px[q + 2] = c[2]; px[q + 3] = 255; }
    for (let i = 0; i < n; i++) paint(i, COLOURS.pending);
    let k = 0;

    const uavs = [];
    for (let u = 0; u < M.uavs; u++) uavs.push(arr('uav' + u + '_rows'));
    const gvTrack = arr('gv_track'), deadline = arr('deadline_track');
    const corridor = arr('corridor_xy'), route = arr('route_xy');
    const traces = [
      { x: column(corridor, 0).map(nanToNull), y: column(corridor, 1).map(nanToNull), mode: 'lines',
        line: { color: '#777', width: 1 }, name: 'corridor', hoverinfo: 'skip' },
      { x: column(route, 0), y: column(route, 1), mode: 'lines', line: { color: '#000', width: 1 },
        name: 'route', hoverinfo: 'skip' },
    ];
    uavs.forEach((rows, u) => {
      const [x, y] = thin(rows, [1, 2], 6000);
      traces.push({ x, y, mode: 'lines', line: { color: UAV_COLOURS[u % 6], width: 0.6, dash: 'dot' },
                    name: M.uavs > 1 ? 'plan, UAV ' + (u + 1) : 'plan', hoverinfo: 'skip', opacity: 0.6 });
    });
    const dynamicStart = traces.length;  // what moves: deadline, vehicle, then the UAVs on top
    traces.push({ x: [], y: [], mode: 'lines', line: { color: DEADLINE_COLOUR, width: 3 }, name: 'deadline',
                  hoverinfo: 'skip' });
    traces.push({ x: [], y: [], mode: 'markers', marker: { color: GV_COLOUR, size: 12, symbol: 'square' },
                  name: 'vehicle', hovertemplate: 'vehicle<extra></extra>' });
    uavs.forEach((rows, u) => {
      const c = UAV_COLOURS[u % 6];
      const who = M.uavs > 1 ? 'UAV ' + (u + 1) : 'UAV';
      traces.push({ x: [], y: [], mode: 'lines', line: { color: c, width: 2 }, name: who + ' flown', hoverinfo: 'skip' });
      traces.push({ x: [], y: [], mode: 'lines', fill: 'toself', line: { color: c, width: 1.5 },
                    fillcolor: 'rgba(0,114,178,0.08)', name: who + ' footprint', hoverinfo: 'skip' });
      traces.push({ x: [], y: [], mode: 'markers', marker: { color: c, size: 11, symbol: 'triangle-up' },
                    name: who, hovertemplate: who + '<extra></extra>' });
    });
    const dynamic = [];
    for (let i = dynamicStart; i < traces.length; i++) dynamic.push(i);
    const layout = axes();
    const half = 0.5 * M.footprint_m, sx = D.scale[0], sy = D.scale[1];
    layout.images = [{
      source: '', xref: 'x', yref: 'y', x: L.x0, y: L.y1, sizex: L.x1 - L.x0, sizey: L.y1 - L.y0,
      sizing: 'stretch', layer: 'below', opacity: 1 }];
    let imageIndex = 0;
    const trailRows = uavs.map((rows) => thin(rows, [1, 2], 1e9));

    // Where everything that moves is at time t: one (x, y) list per dynamic trace.
    function moving(t) {
      const xs = [], ys = [], states = [];
      const d = interpRow(deadline, t);
      xs.push([d[0], d[2]]); ys.push([d[1], d[3]]);
      const g = interpRow(gvTrack, t);
      const onRoute = Number.isFinite(g[0]) && Number.isFinite(g[1]);
      xs.push([onRoute ? g[0] : null]); ys.push([onRoute ? g[1] : null]);  // null: not drawn
      uavs.forEach((rows, u) => {
        const [x, y, h] = interpRow(rows, t);
        const j = lastAtOrBefore(rows, t) + 1;
        xs.push(trailRows[u][0].slice(0, j).concat([x]));
        ys.push(trailRows[u][1].slice(0, j).concat([y]));
        const heading = M.orientation === 'heading' ? h : 0;
        const c = Math.cos(heading), s = Math.sin(heading), fx = [], fy = [];
        for (const [a, b] of [[1, 1], [1, -1], [-1, -1], [-1, 1], [1, 1]]) {
          fx.push(x + (a * half * c - b * half * s) * sx);
          fy.push(y + (a * half * s + b * half * c) * sy);
        }
        xs.push(fx); ys.push(fy);
        xs.push([x]); ys.push([y]);
        states.push({ x, y, heading: h });
      });
      return { xs, ys, states, d, g, onRoute };
    }
    function frame(t) {
      const c0 = performance.now();
      const kNew = upperBound(order, t);
      if (kNew > k) for (let i = k; i < kNew; i++) paint(i, finalColour[final[i]]);
      else for (let i = kNew; i < k; i++) paint(i, COLOURS.pending);
      k = kNew;
      ctx.putImageData(img, 0, 0);
      const c1 = performance.now();
      const { xs, ys, states, d, g, onRoute } = moving(t);
      const update = {};
      update['images[' + imageIndex + '].source'] = canvas.toDataURL('image/png');
      const c2 = performance.now();
      view.drawn = Promise.all([Plotly.relayout(gd, update), redrawTraces(xs, ys, dynamic)]);
      const c3 = performance.now();
      view.timing = { cells_ms: c1 - c0, image_ms: c2 - c1, plot_ms: c3 - c2 };
      const seen = seenPrefix[k], late = latePrefix[k];
      view.state = {
        t, k, seen, late, never: k - seen - late, expired: k - seen, pending: n - k, total: n,
        uav: states, gv: onRoute ? { x: g[0], y: g[1] } : null,
        deadline: [[d[0], d[1]], [d[2], d[3]]], min_slack_s: minSlack[k],
      };
      showPanel(view.state);
      label.textContent = 't = ' + t.toFixed(1) + ' s of ' + tEnd.toFixed(1) + ' s';
    }
    function showPanel(s) {
      const sum = M.summary || {};
      const pct = (v) => (s.total ? (100 * v / s.total).toFixed(2) : '0') + ' %';
      const sw = (c) => '<span class="sw" style="background:rgb(' + c.join(',') + ')"></span>';
      panel.innerHTML = '<table>' +
        '<tr><th colspan="2">at t = ' + s.t.toFixed(1) + ' s</th></tr>' +
        '<tr><td>' + sw(COLOURS.seen) + 'seen in time</td><td class="n" id="n-seen">' + s.seen.toLocaleString('en') + ' (' + pct(s.seen) + ')</td></tr>' +
        '<tr><td>' + sw(COLOURS.late) + 'expired, seen later</td><td class="n" id="n-late">' + s.late.toLocaleString('en') + '</td></tr>' +
        '<tr><td>' + sw(COLOURS.never) + 'expired, never seen</td><td class="n" id="n-never">' + s.never.toLocaleString('en') + '</td></tr>' +
        '<tr><td>' + sw(COLOURS.pending) + 'not yet due</td><td class="n" id="n-pending">' + s.pending.toLocaleString('en') + '</td></tr>' +
        '<tr><td>smallest margin so far</td><td class="n">' + fmt(s.min_slack_s, 1) + ' s</td></tr>' +
        '<tr><th colspan="2">the run</th></tr>' +
        '<tr><td>planner</td><td class="n">' + (sum.planner || '') + '</td></tr>' +
        '<tr><td>UAV speed' + (M.uavs > 1 ? 's' : '') + '</td><td class="n">' + M.uav_speeds_mps.map((v) => v.toFixed(2)).join(', ') + ' m/s</td></tr>' +
        '<tr><td>vehicle speed</td><td class="n">' + fmt(sum.gv_speed_mps, 2) + ' m/s</td></tr>' +
        '<tr><td>width, footprint</td><td class="n">' + fmt(sum.width_m, 1) + ' m, ' + fmt(M.footprint_m, 1) + ' m</td></tr>' +
        '<tr><td>cells (' + fmt(sum.cell_m, 2) + ' m)</td><td class="n">' + n.toLocaleString('en') + '</td></tr>' +
        '<tr><td>seen in time at the end</td><td class="n">' + (100 * (sum.coverage_fraction || 0)).toFixed(3) + ' %</td></tr>' +
        '</table>';
    }
    view.layerCounts = () => {  // cells of each colour in the layer image, by its pixels
      const out = { seen: 0, late: 0, never: 0, pending: 0 };
      const names = ['seen', 'late', 'never', 'pending'];
      const cs = [COLOURS.seen, COLOURS.late, COLOURS.never, COLOURS.pending];
      const data = ctx.getImageData(0, 0, L.nx, L.ny).data;
      for (let i = 0; i < n; i++) {
        const q = canvasIndex[i];
        for (let c = 0; c < 4; c++) {
          if (data[q] === cs[c][0] && data[q + 1] === cs[c][1] && data[q + 2] === cs[c][2]) { out[names[c]] += 1; break; }
        }
      }
      return out;
    };
    const start = moving(0);  // traces drawn empty would never be drawn by redrawTraces
    dynamic.forEach((i, j) => { traces[i].x = start.xs[j]; traces[i].y = start.ys[j]; });
    Plotly.newPlot(gd, traces, layout, { responsive: true, displaylogo: false, scrollZoom: true }).then(() => {
      setupControls(M.t_end_s, frame, 's');
      setTime(0, false);
      addTiles(L.x0, L.y0, L.x1, L.y1, (count) => { imageIndex = count; frame(current); });
      view.ready = true;
    });
  }

  // ------------------------------------------------------------------ missions
  function missionView() {
    const xy = arr('item_xy'), times = arr('item_t_s');
    const items = M.items;
    const xs = [], ys = [], text = [];
    items.forEach((it, i) => {
      const x = xy[2 * i], y = xy[2 * i + 1];
      if (Number.isFinite(x) && Number.isFinite(y)) {
        xs.push(x); ys.push(y);
        text.push('#' + (i + 1) + ' ' + it.name + (it.hold_s > 0 ? ', hold ' + it.hold_s.toFixed(1) + ' s' : ''));
      }
    });
    const traces = [
      { x: xs, y: ys, mode: 'lines+markers', line: { color: UAV_COLOURS[0], width: 1.5 },
        marker: { size: 5 }, text, hovertemplate: '%{text}<extra></extra>', name: 'mission' },
      { x: [xs[0]], y: [ys[0]], mode: 'markers', marker: { size: 14, color: '#D55E00', symbol: 'circle-open', line: { width: 3 } },
        name: 'current item', hoverinfo: 'skip' },
    ];
    let rowsHtml = '<table><tr><th>#</th><th>command</th><th>what</th></tr>';
    items.forEach((it, i) => {
      const ps = it.params.map((v) => (v === null ? '–' : (+v.toFixed(2)).toString())).join(', ');
      rowsHtml += '<tr id="item-' + i + '"><td class="n">' + (i + 1) + '</td><td>' + it.name +
        '</td><td>' + it.kind + (it.hold_s > 0 ? ', hold ' + it.hold_s.toFixed(1) + ' s' : '') +
        '<br><small>' + ps + '</small></td></tr>';
    });
    panel.innerHTML = rowsHtml + '</table>';
    let last = -1;
    function frame(v) {
      const i = Math.min(items.length - 1, Math.floor(v));
      if (last >= 0) document.getElementById('item-' + last).classList.remove('current');
      const row = document.getElementById('item-' + i);
      row.classList.add('current');
      row.scrollIntoView({ block: 'nearest' });
      last = i;
      const x = xy[2 * i], y = xy[2 * i + 1], has = Number.isFinite(x) && Number.isFinite(y);
      view.drawn = redrawTraces([[has ? x : null]], [[has ? y : null]], [1]);
      view.state = { item: i, kind: items[i].kind, command: items[i].command, name: items[i].name,
                     x: has ? x : null, y: has ? y : null, t: Number.isFinite(times[i]) ? times[i] : null };
      label.textContent = 'item ' + (i + 1) + ' of ' + items.length + ': ' + items[i].name;
    }
    const layout = axes();
    const x0 = Math.min(...xs), x1 = Math.max(...xs), y0 = Math.min(...ys), y1 = Math.max(...ys);
    layout.images = [];
    Plotly.newPlot(gd, traces, layout, { responsive: true, displaylogo: false, scrollZoom: true }).then(() => {
      setupControls(items.length - 1e-9, frame, 'item');
      setTime(0, false);
      addTiles(x0, y0, x1, y1, null);
      view.ready = true;
    });
  }

  document.getElementById('notes').textContent = (M.notes || []).join(' · ');
  try {
    if (D.kind === 'known') knownView();
    else if (D.kind === 'mission') missionView();
    else throw new Error('unknown view kind ' + D.kind);
  } catch (e) {
    view.errors.push(String(e));
    panel.textContent = 'cannot show this run: ' + e;
    throw e;
  }
})();
