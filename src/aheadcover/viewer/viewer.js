// aheadcover view, the shared part: the glue between a run's data and plotly.js (decoding the
// arrays, the time slider and play button, axes, map tiles). Each kind of view is in view_*.js. The data is the JSON of the script element "run-data", its
// arrays base64 binary. Everything the page shows at time t is in window.aheadcoverView,
// which the browser tests read.
(function () {
  'use strict';
  const D = JSON.parse(document.getElementById('run-data').textContent);
  const M = D.meta;
  const TYPES = { float64: Float64Array, float32: Float32Array, int32: Int32Array, uint8: Uint8Array };
  const COLOURS = {
    seen: [0, 158, 115], late: [230, 159, 0], never: [170, 51, 119], pending: [221, 221, 221],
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

  // The arrays, decoded once before any view starts (AC.start): base64, then inflated
  // (DecompressionStream), un-shuffled and summed as html.py's encode_array says.
  const decoded = {};
  async function decode(a) {
    const bin = atob(a.b64);
    let bytes = new Uint8Array(bin.length);
    for (let i = 0; i < bin.length; i++) bytes[i] = bin.charCodeAt(i);
    if (a.codec === 'deflate') {
      const stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream('deflate'));
      bytes = new Uint8Array(await new Response(stream).arrayBuffer());
    }
    const T = TYPES[a.dtype];
    if (a.shuffle) {
      const size = T.BYTES_PER_ELEMENT, n = bytes.length / size, out = new Uint8Array(bytes.length);
      for (let b = 0; b < size; b++) for (let i = 0; i < n; i++) out[i * size + b] = bytes[b * n + i];
      bytes = out;
    }
    const out = new T(bytes.buffer, bytes.byteOffset, bytes.length / T.BYTES_PER_ELEMENT);
    if (a.delta) for (let i = 1; i < out.length; i++) out[i] += out[i - 1];
    out.cols = a.shape.length > 1 ? a.shape[1] : 1;
    out.rows = a.shape[0];
    return out;
  }
  async function decodeAll() {
    for (const name of Object.keys(D.arrays)) decoded[name] = await decode(D.arrays[name]);
  }
  function arr(name) { return decoded[name] || null; }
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

  // The cells by state on a canvas under the plot, repainted between the old and the new t.
  function cellLayer() {
    const L = M.layer;
    const order = arr('layer_t'), final = arr('layer_final'), pixel = arr('layer_pixel');
    const minSlack = arr('layer_min_slack');
    const n = order.length;
    const seenPrefix = new Int32Array(n + 1), latePrefix = new Int32Array(n + 1);
    for (let i = 0; i < n; i++) {
      seenPrefix[i + 1] = seenPrefix[i] + (final[i] === 0 ? 1 : 0);
      latePrefix[i + 1] = latePrefix[i] + (final[i] === 1 ? 1 : 0);
    }
    const canvas = document.createElement('canvas');
    canvas.width = L.nx; canvas.height = L.ny;
    const ctx = canvas.getContext('2d');
    const img = ctx.createImageData(L.nx, L.ny), px = img.data;
    const at = new Int32Array(n);
    for (let i = 0; i < n; i++) {
      const row = Math.floor(pixel[i] / L.nx), col = pixel[i] - row * L.nx;
      at[i] = ((L.ny - 1 - row) * L.nx + col) * 4;
    }
    const finalColour = [COLOURS.seen, COLOURS.late, COLOURS.never];
    function paint(i, c) { const q = at[i]; px[q] = c[0]; px[q + 1] = c[1]; px[q + 2] = c[2]; px[q + 3] = 255; }
    for (let i = 0; i < n; i++) paint(i, COLOURS.pending);
    let k = 0;
    const box = { x0: L.x0, y0: L.y0, x1: L.x1, y1: L.y1 };
    return {
      box, n,
      image: { source: '', xref: 'x', yref: 'y', x: box.x0, y: box.y1, sizex: box.x1 - box.x0,
               sizey: box.y1 - box.y0, sizing: 'stretch', layer: 'below', opacity: 1 },
      to(t) {  // paint the cells up to t; the counts at t
        const kNew = upperBound(order, t);
        if (kNew > k) for (let i = k; i < kNew; i++) paint(i, finalColour[final[i]]);
        else for (let i = kNew; i < k; i++) paint(i, COLOURS.pending);
        k = kNew;
        ctx.putImageData(img, 0, 0);
        const seen = seenPrefix[k], late = latePrefix[k];
        return { k, seen, late, never: k - seen - late, expired: k - seen, pending: n - k, total: n,
                 min_slack_s: k > 0 && minSlack[k - 1] < 1e29 ? minSlack[k - 1] : Infinity };
      },
      url() { return canvas.toDataURL('image/png'); },
      pixels() {  // cells of each colour in the layer image, read back from its pixels
        const out = { seen: 0, late: 0, never: 0, pending: 0 };
        const names = ['seen', 'late', 'never', 'pending'];
        const cs = [COLOURS.seen, COLOURS.late, COLOURS.never, COLOURS.pending];
        const data = ctx.getImageData(0, 0, L.nx, L.ny).data;
        for (let i = 0; i < n; i++) {
          const q = at[i];
          for (let c = 0; c < 4; c++) {
            if (data[q] === cs[c][0] && data[q + 1] === cs[c][1] && data[q + 2] === cs[c][2]) { out[names[c]] += 1; break; }
          }
        }
        return out;
      },
    };
  }

  // ------------------------------------------------------------------ what the views share
  const AC = {
    D, M, COLOURS, UAV_COLOURS, GV_COLOUR, DEADLINE_COLOUR, gd, panel, label, view,
    arr, column, nanToNull, thin, lastAtOrBefore, upperBound, interpRow, fmt, axes, redrawTraces,
    addTiles, setupControls, setTime, cellLayer, now: () => current, kinds: {},
  };
  // Each view kind (view_*.js) adds AC.kinds[kind]; the page's last line calls AC.start().
  AC.start = function () {
    document.getElementById('notes').textContent = (M.notes || []).join(' · ');
    const fail = (e) => {
      view.errors.push(String(e));
      panel.textContent = 'cannot show this run: ' + e;
      throw e;
    };
    decodeAll().then(() => {
      if (!AC.kinds[D.kind]) throw new Error('unknown view kind ' + D.kind);
      AC.kinds[D.kind]();
    }).catch(fail);
  };
  window.aheadcoverViewer = AC;
})();
