// aheadcover view: selective-coverage runs (ch. 5: obstacles, hidden cells, sweep lines with
// their windows, the tour with its waits, the UAV, the vehicle and the deadline).
(function (AC) {
  'use strict';
  const { D, M, COLOURS, UAV_COLOURS, GV_COLOUR, DEADLINE_COLOUR, gd, panel, label, view,
          arr, column, nanToNull, thin, lastAtOrBefore, upperBound, interpRow, fmt, axes,
          redrawTraces, addTiles, setupControls, setTime } = AC;
  // cell colours: the vehicle's view, and the hidden cells (covered in time, closed unseen, open)
  const CELL = {
    unseen: [238, 238, 238], vehicle: [184, 196, 206], open: [204, 121, 167],
    covered: COLOURS.seen, missed: COLOURS.never,
  };
  const LINE = { done: '#332288', pending: '#E69F00', missed: '#999999' };
  const FINAL_COVERED = 0, FINAL_MISSED = 1, FINAL_VEHICLE = 2;

  // Every cell changes colour once: a hidden cell when first covered (by its close time) or
  // when it closes unseen, a corridor cell when the vehicle first sees it. Sorted by that time,
  // the cells changed by t are a prefix (found by bisection), as in the known-route view.
  function cellLayer() {
    const G = M.grid;
    const hf = arr('hidden_flat'), hc = arr('hidden_close_s'), hs = arr('hidden_seen_s');
    const vf = arr('visible_flat'), vs = arr('visible_seen_s');
    const nh = hf.length, n = nh + vf.length;
    const change = new Float64Array(n), final = new Uint8Array(n), flat = new Int32Array(n);
    for (let i = 0; i < nh; i++) {
      const inTime = hs[i] <= hc[i] + 1e-9;
      change[i] = inTime ? hs[i] : hc[i]; final[i] = inTime ? FINAL_COVERED : FINAL_MISSED; flat[i] = hf[i];
    }
    for (let j = 0; j < vf.length; j++) { change[nh + j] = vs[j]; final[nh + j] = FINAL_VEHICLE; flat[nh + j] = vf[j]; }
    const idx = Array.from({ length: n }, (_, i) => i);
    idx.sort((a, b) => (change[a] < change[b] ? -1 : change[a] > change[b] ? 1 : a - b));
    let block = 1;
    while (Math.ceil(G.nx / block) * Math.ceil(G.ny / block) > 4e6) block += 1;
    const lx = Math.ceil(G.nx / block), ly = Math.ceil(G.ny / block);
    const canvas = document.createElement('canvas');
    canvas.width = lx; canvas.height = ly;
    const ctx = canvas.getContext('2d');
    const img = ctx.createImageData(lx, ly), px = img.data;
    const order = new Float64Array(n), fin = new Uint8Array(n), at = new Int32Array(n);
    const covPrefix = new Int32Array(n + 1), missPrefix = new Int32Array(n + 1);
    idx.forEach((i, r) => {
      order[r] = change[i]; fin[r] = final[i];
      const row = Math.floor(flat[i] / G.nx), col = flat[i] - row * G.nx;
      at[r] = ((ly - 1 - Math.floor(row / block)) * lx + Math.floor(col / block)) * 4;
      covPrefix[r + 1] = covPrefix[r] + (final[i] === FINAL_COVERED ? 1 : 0);
      missPrefix[r + 1] = missPrefix[r] + (final[i] === FINAL_MISSED ? 1 : 0);
    });
    const finalColour = [CELL.covered, CELL.missed, CELL.vehicle];
    function paint(r, c) { const q = at[r]; px[q] = c[0]; px[q + 1] = c[1]; px[q + 2] = c[2]; px[q + 3] = 255; }
    function before(r) { paint(r, fin[r] === FINAL_VEHICLE ? CELL.unseen : CELL.open); }
    for (let r = 0; r < n; r++) before(r);
    let k = -1;
    return {
      nh, nv: n - nh,
      update(t) {  // repaint the cells between the old and the new prefix; false: unchanged
        const kNew = upperBound(order, t);
        if (kNew === k) return false;
        if (k < 0) k = 0;
        if (kNew > k) for (let r = k; r < kNew; r++) paint(r, finalColour[fin[r]]);
        else for (let r = kNew; r < k; r++) before(r);
        k = kNew;
        ctx.putImageData(img, 0, 0);
        return true;
      },
      counts() {
        const covered = covPrefix[k], missed = missPrefix[k];
        return { covered, closed_unseen: missed, open: nh - covered - missed,
                 vehicle_seen: k - covered - missed, hidden: nh, visible: n - nh };
      },
      url: () => canvas.toDataURL('image/png'),
      pixels() {  // cells of each colour in the image, by its pixels (for the tests)
        const data = ctx.getImageData(0, 0, lx, ly).data, out = { covered: 0, missed: 0, open: 0 };
        for (let r = 0; r < n; r++) {
          if (fin[r] === FINAL_VEHICLE) continue;
          const q = at[r], c = [data[q], data[q + 1], data[q + 2]];
          for (const name of ['covered', 'missed', 'open']) {
            if (CELL[name].every((v, j) => v === c[j])) { out[name] += 1; break; }
          }
        }
        return out;
      },
    };
  }

  // The sweep lines: windows, the tour's order and times, and their state at t.
  function sweepLines() {
    const seg = arr('sweeps_xy'), op = arr('sweep_open_s'), cl = arr('sweep_close_s');
    const ord = arr('sweep_order'), dir = arr('sweep_dir'), flown = arr('sweep_flown_s');
    const reward = arr('sweep_reward');
    const n = ord.length;
    const lines = [];
    for (let i = 0; i < n; i++) {
      lines.push({
        ax: seg[6 * i], ay: seg[6 * i + 1], bx: seg[6 * i + 2], by: seg[6 * i + 3],
        open: Math.min(op[2 * i], op[2 * i + 1]), close: Math.max(cl[2 * i], cl[2 * i + 1]),
        win: [[op[2 * i], cl[2 * i]], [op[2 * i + 1], cl[2 * i + 1]]], order: ord[i], dir: dir[i],
        start: flown[2 * i], end: flown[2 * i + 1], reward: reward[i],
      });
    }
    function state(l, t) {  // 0 done, 1 pending, 2 missed: aheadcover.viewer.selective.sweep_states
      if (l.order > 0) return l.end <= t ? 0 : 1;
      return l.close < t ? 2 : 1;
    }
    return {
      lines,
      at(t) {
        const xs = [[], [], []], ys = [[], [], []], c = { done: 0, pending: 0, missed: 0, open: 0 };
        for (const l of lines) {
          const s = state(l, t);
          xs[s].push(l.ax, l.bx, null); ys[s].push(l.ay, l.by, null);
          if (s === 0) c.done += 1; else if (s === 2) c.missed += 1;
          else { c.pending += 1; if (l.open <= t && t <= l.close) c.open += 1; }
        }
        for (let s = 0; s < 3; s++) if (!xs[s].length) { xs[s].push(null); ys[s].push(null); }
        return { xs, ys, counts: c };
      },
    };
  }

  // The tour: one row per vertex (start, lines in order, finish) and what the UAV does at t.
  function tourOf() {
    const T = arr('tour_table'), xy = arr('tour_xy');
    const rows = [];
    for (let i = 0; i < T.rows; i++) {
      const r = (j) => T[i * T.cols + j];
      rows.push({ vertex: r(0), line: r(1), arrival: r(2), start: r(3), end: r(4), wait: r(5),
                  late: r(6), x: xy[2 * i], y: xy[2 * i + 1] });
    }
    function doing(t) {
      for (let i = 1; i < rows.length; i++) {
        const r = rows[i], last = i === rows.length - 1;
        if (t < r.arrival) return { kind: last ? 'to finish' : 'transit', step: i };
        if (last) return { kind: 'at finish', step: i };
        if (t < r.start) return { kind: 'wait', step: i };
        if (t < r.end) return { kind: 'sweep', step: i };
      }
      return { kind: 'at finish', step: rows.length - 1 };
    }
    return { rows, doing };
  }

  function staticTraces(L, tour) {
    const obst = arr('obstacles_xy'), bounds = arr('bounds_xy'), route = arr('route_xy');
    const corridor = arr('corridor_xy'), ends = arr('ends_xy'), uav = arr('uav0_rows');
    const xyOf = (a) => [column(a, 0).map(nanToNull), column(a, 1).map(nanToNull)];
    const [ox, oy] = xyOf(obst), [bx, by] = xyOf(bounds), [cx, cy] = xyOf(corridor);
    const [plx, ply] = thin(uav, [1, 2], 6000);
    const hover = L.lines.map((l, i) => 'line ' + (i + 1) + ', reward ' + l.reward.toFixed(0) +
      '<br>window → [' + fmt(l.win[0][0], 1) + ', ' + fmt(l.win[0][1], 1) + '] s, ← [' +
      fmt(l.win[1][0], 1) + ', ' + fmt(l.win[1][1], 1) + '] s<br>' +
      (l.order > 0 ? 'flown ' + ordinal(l.order) + ', ' + fmt(l.start, 1) + '–' + fmt(l.end, 1) + ' s' : 'not flown'));
    const stops = tour.rows.slice(1, -1);
    const waits = stops.filter((r) => r.wait > 1e-6);
    const traces = [
      { x: bx, y: by, mode: 'lines', line: { color: '#000', width: 0.8 }, name: 'world', hoverinfo: 'skip', showlegend: false },
      { x: cx, y: cy, mode: 'lines', line: { color: '#777', width: 1 }, name: 'corridor', hoverinfo: 'skip' },
      { x: ox.length ? ox : [null], y: oy.length ? oy : [null], mode: 'lines', fill: 'toself', fillcolor: '#3a3a3a',
        line: { color: '#000', width: 0.5 }, name: 'obstacles', hoverinfo: 'skip' },
      { x: column(route, 0), y: column(route, 1), mode: 'lines', line: { color: '#000', width: 1.2 }, name: 'route', hoverinfo: 'skip' },
      { x: plx, y: ply, mode: 'lines', line: { color: UAV_COLOURS[0], width: 0.7, dash: 'dot' }, opacity: 0.7,
        name: 'plan', hoverinfo: 'skip' },
      { x: L.lines.map((l) => 0.5 * (l.ax + l.bx)), y: L.lines.map((l) => 0.5 * (l.ay + l.by)), mode: 'markers',
        marker: { size: 7, color: 'rgba(0,0,0,0)' }, text: hover, hovertemplate: '%{text}<extra></extra>',
        name: 'sweep lines (hover)', showlegend: false },
      { x: stops.map((r) => r.x), y: stops.map((r) => r.y), mode: 'text', text: stops.map((r, i) => String(i + 1)),
        textposition: 'top right', textfont: { size: 12, color: '#332288' }, name: 'tour order', hoverinfo: 'skip',
        showlegend: false },
      { x: waits.length ? waits.map((r) => r.x) : [null], y: waits.length ? waits.map((r) => r.y) : [null],
        mode: 'markers', marker: { size: 12, color: '#332288', symbol: 'circle-open', line: { width: 2 } },
        text: waits.map((r) => 'wait ' + r.wait.toFixed(1) + ' s before line ' + (r.line + 1)),
        hovertemplate: '%{text}<extra></extra>', name: 'waits' },
      { x: [ends[0], ends[2]], y: [ends[1], ends[3]], mode: 'markers', marker: { size: 10, color: ['#009E73', '#D55E00'],
        symbol: ['circle', 'square'] }, text: ['start', 'finish'], hovertemplate: '%{text}<extra></extra>', name: 'start, finish' },
    ];
    return traces;
  }
  function ordinal(k) {
    const s = ['th', 'st', 'nd', 'rd'], v = k % 100;
    return k + (s[(v - 20) % 10] || s[v] || s[0]);
  }

  // The side panel: built once; each frame sets its numbers and moves the current tour row.
  function panelOf(L, tour, layer) {
    const sum = M.summary || {};
    const sw = (c) => '<span class="sw" style="background:' + (typeof c === 'string' ? c : 'rgb(' + c.join(',') + ')') + '"></span>';
    const row = (swatch, what, id) => '<tr><td>' + (swatch ? sw(swatch) : '') + what + '</td><td class="n" style="white-space:nowrap" id="' + id + '"></td></tr>';
    const fixed = (what, value) => '<tr><td>' + what + '</td><td class="n">' + value + '</td></tr>';
    const bound = sum.reward_bound != null && sum.reward_bound > sum.reward + 1e-6 ? fixed('solver\'s bound', fmt(sum.reward_bound, 0)) : '';
    const counts = layer.counts();
    let html = '<table><tr><th colspan="2" id="p-time"></th></tr><tr><td colspan="2" id="doing"></td></tr>' +
      row(LINE.done, 'sweep lines flown', 'n-done') + row(LINE.pending, 'to fly or still open', 'n-pending') +
      row(LINE.missed, 'closed, not flown', 'n-missed') + row(CELL.covered, 'hidden, covered in time', 'n-covered') +
      row(CELL.missed, 'hidden, closed unseen', 'n-closed') + row(CELL.open, 'hidden, still open', 'n-open') +
      row(CELL.vehicle, 'seen by the vehicle', 'n-vehicle') +
      '<tr><th colspan="2">the run</th></tr>' +
      fixed('method', (sum.method || '') + ' (' + (sum.status || '') + ')') +
      '<tr><td>score (reward)</td><td class="n" id="score">' + fmt(sum.reward, 0) + '</td></tr>' + bound +
      fixed('covered (simulated)', (sum.simulated_covered ?? '') + ' of ' + counts.hidden) +
      fixed('UAV, vehicle speed', fmt(M.uav_speed_mps, 1) + ', ' + fmt(M.gv_speed_mps, 1) + ' m/s') +
      fixed('UAV flies, waits', fmt(sum.uav_distance_m, 0) + ' m, ' + fmt(sum.wait_s, 1) + ' s') +
      fixed('w, d, footprint', fmt(M.width_m, 0) + ', ' + fmt(M.d_m, 0) + ', ' + fmt(M.footprint_m, 0) + ' m') +
      (sum.lateness_s > 1e-6 ? fixed('late by up to', fmt(sum.lateness_s, 2) + ' s') : '') +
      '</table><table id="tour"><tr><th colspan="5">the tour (' + (tour.rows.length - 2) + ' of ' + L.lines.length + ' lines)</th></tr>' +
      '<tr><th>#</th><th>line</th><th class="n">start</th><th class="n">wait</th><th class="n">window</th></tr>';
    tour.rows.slice(1, -1).forEach((r, i) => {
      const l = L.lines[r.line], w = l.win[l.dir];
      html += '<tr id="step-' + (i + 1) + '"><td class="n">' + (i + 1) + '</td><td>' + (r.line + 1) +
        (l.dir ? ' ←' : ' →') + '</td><td class="n">' + r.start.toFixed(1) + '</td><td class="n">' +
        (r.wait > 1e-6 ? r.wait.toFixed(1) : '') + '</td><td class="n">[' + fmt(w[0], 0) + ', ' + fmt(w[1], 0) + ']' +
        (r.late > 1e-6 ? ' late ' + r.late.toFixed(1) : '') + '</td></tr>';
    });
    const fin = tour.rows[tour.rows.length - 1];
    html += '<tr id="step-' + (tour.rows.length - 1) + '"><td></td><td>finish</td><td class="n">' + fin.arrival.toFixed(1) +
      '</td><td></td><td class="n">≤ ' + fmt(M.t_max_s, 0) + '</td></tr></table>';
    panel.innerHTML = html;
    const el = (id) => document.getElementById(id);
    const fields = { time: el('p-time'), doing: el('doing'), done: el('n-done'), pending: el('n-pending'),
                     missed: el('n-missed'), covered: el('n-covered'), closed: el('n-closed'), open: el('n-open'),
                     vehicle: el('n-vehicle') };
    const steps = tour.rows.map((_, i) => (i ? el('step-' + i) : null));
    let current = -1;
    const WHAT = { transit: 'flying to line ', wait: 'waiting for line ', sweep: 'sweeping line ' };
    return {
      update(s) {
        const r = tour.rows[s.doing.step], what = WHAT[s.doing.kind];
        const left = s.doing.kind === 'wait' ? ' (' + (r.start - s.t).toFixed(1) + ' s more)' : '';
        fields.time.textContent = 'at t = ' + s.t.toFixed(1) + ' s';
        fields.doing.textContent = 'UAV ' + (what ? what + (s.doing.line + 1) + left : s.doing.kind);
        fields.done.textContent = s.done;
        fields.pending.textContent = s.pending + (s.open ? ', ' + s.open + ' open' : '');
        fields.missed.textContent = s.missed;
        fields.covered.textContent = s.cells.covered + ' / ' + s.cells.hidden;
        fields.closed.textContent = s.cells.closed_unseen;
        fields.open.textContent = s.cells.open;
        fields.vehicle.textContent = s.cells.vehicle_seen + ' / ' + s.cells.visible;
        if (s.doing.step === current) return;
        steps.forEach((tr, i) => { if (tr) tr.style.color = i < s.doing.step ? '#888' : ''; });
        if (current > 0) steps[current].classList.remove('current');
        current = s.doing.step;
        steps[current].classList.add('current');
        steps[current].scrollIntoView({ block: 'nearest' });
      },
    };
  }

  function selectiveView() {
    const layer = cellLayer(), L = sweepLines(), tour = tourOf();
    const uav = arr('uav0_rows'), gvTrack = arr('gv_track'), deadline = arr('deadline_track');
    const grid = arr('grid_xy'), zoom = arr('zoom_xy'), bounds = arr('bounds_xy');
    const traces = staticTraces(L, tour);
    const panelView = panelOf(L, tour, layer);
    const dynamicStart = traces.length;
    traces.push({ x: [null], y: [null], mode: 'lines', line: { color: LINE.missed, width: 1.5, dash: 'dash' }, name: 'lines missed', hoverinfo: 'skip' });
    traces.push({ x: [null], y: [null], mode: 'lines', line: { color: LINE.pending, width: 2.5 }, name: 'lines to fly or open', hoverinfo: 'skip' });
    traces.push({ x: [null], y: [null], mode: 'lines', line: { color: LINE.done, width: 3 }, name: 'lines flown', hoverinfo: 'skip' });
    traces.push({ x: [null], y: [null], mode: 'lines', line: { color: DEADLINE_COLOUR, width: 3 }, name: 'deadline', hoverinfo: 'skip' });
    traces.push({ x: [null], y: [null], mode: 'markers', marker: { color: GV_COLOUR, size: 12, symbol: 'square' },
                  name: 'vehicle', hovertemplate: 'vehicle<extra></extra>' });
    traces.push({ x: [null], y: [null], mode: 'lines', line: { color: UAV_COLOURS[0], width: 2 }, name: 'UAV flown', hoverinfo: 'skip' });
    traces.push({ x: [null], y: [null], mode: 'lines', fill: 'toself', line: { color: UAV_COLOURS[0], width: 1.5 },
                  fillcolor: 'rgba(0,114,178,0.08)', name: 'footprint', hoverinfo: 'skip' });
    traces.push({ x: [null], y: [null], mode: 'markers', marker: { color: UAV_COLOURS[0], size: 11, symbol: 'triangle-up' },
                  name: 'UAV', hovertemplate: 'UAV<extra></extra>' });
    const dynamic = traces.map((_, i) => i).slice(dynamicStart);
    const trail = thin(uav, [1, 2], 1e9);
    const half = 0.5 * M.footprint_m, sx = D.scale[0], sy = D.scale[1];

    function moving(t) {
      const lines = L.at(t);
      const xs = [lines.xs[2], lines.xs[1], lines.xs[0]], ys = [lines.ys[2], lines.ys[1], lines.ys[0]];
      const d = interpRow(deadline, t);
      xs.push([d[0], d[2]]); ys.push([d[1], d[3]]);
      const g = interpRow(gvTrack, t), onRoute = Number.isFinite(g[0]) && Number.isFinite(g[1]);
      xs.push([onRoute ? g[0] : null]); ys.push([onRoute ? g[1] : null]);
      const [x, y] = interpRow(uav, t);
      const i = lastAtOrBefore(uav, t), j = Math.min(Math.max(i, 0), uav.rows - 1);
      const h = uav[j * 4 + 3];
      xs.push(trail[0].slice(0, i + 1).concat([x])); ys.push(trail[1].slice(0, i + 1).concat([y]));
      const c = Math.cos(h), s = Math.sin(h), fx = [], fy = [];
      for (const [a, b] of [[1, 1], [1, -1], [-1, -1], [-1, 1], [1, 1]]) {
        fx.push(x + (a * half * c - b * half * s) * sx); fy.push(y + (a * half * s + b * half * c) * sy);
      }
      xs.push(fx); ys.push(fy);
      xs.push([x]); ys.push([y]);
      return { xs, ys, lines: lines.counts, uav: { x, y, heading: h }, gv: onRoute ? { x: g[0], y: g[1] } : null,
               deadline: [[d[0], d[1]], [d[2], d[3]]] };
    }
    const layout = axes();
    layout.xaxis.range = [zoom[0], zoom[2]];
    layout.yaxis.range = [zoom[1], zoom[3]];
    layout.images = [{ source: '', xref: 'x', yref: 'y', x: grid[0], y: grid[3], sizex: grid[2] - grid[0],
                       sizey: grid[3] - grid[1], sizing: 'stretch', layer: 'below', opacity: 1 }];
    let imageIndex = 0, imageStale = true;

    function frame(t) {
      const c0 = performance.now();
      const changed = layer.update(t) || imageStale;
      imageStale = false;
      const c1 = performance.now();
      const m = moving(t);
      const draws = [redrawTraces(m.xs, m.ys, dynamic)];
      const c2 = performance.now();
      let c3 = c2;
      if (changed) {
        const update = {};
        update['images[' + imageIndex + '].source'] = layer.url();
        c3 = performance.now();
        draws.push(Plotly.relayout(gd, update));
      }
      const c4 = performance.now();
      view.drawn = Promise.all(draws);
      const cells = layer.counts(), doing = tour.doing(t);
      const row = tour.rows[doing.step];
      view.state = {
        t, uav: m.uav, gv: m.gv, deadline: m.deadline,
        done: m.lines.done, pending: m.lines.pending, missed: m.lines.missed, open: m.lines.open,
        lines: L.lines.length, cells, covered: cells.covered,
        doing: { kind: doing.kind, step: doing.step, line: row.line >= 0 ? row.line : null },
      };
      const c5 = performance.now();
      panelView.update(view.state);
      view.timing = { cells_ms: c1 - c0, traces_ms: c2 - c1, image_ms: c3 - c2, relayout_ms: c4 - c3,
                      panel_ms: performance.now() - c5 };
      label.textContent = 't = ' + t.toFixed(1) + ' s of ' + M.t_end_s.toFixed(1) + ' s';
    }
    view.layerCounts = () => layer.pixels();
    const start = moving(0);  // traces drawn empty would never be drawn by redrawTraces
    dynamic.forEach((i, j) => { traces[i].x = start.xs[j]; traces[i].y = start.ys[j]; });
    Plotly.newPlot(gd, traces, layout, { responsive: true, displaylogo: false, scrollZoom: true }).then(() => {
      setupControls(M.t_end_s, frame, 's');
      setTime(0, false);
      addTiles(bounds[0], bounds[1], bounds[4], bounds[5], (count) => {
        imageIndex = count; imageStale = true; frame(AC.now());
      });
      view.ready = true;
    });
  }
  AC.kinds.selective = selectiveView;
})(window.aheadcoverViewer);
