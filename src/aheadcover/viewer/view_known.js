// aheadcover view: known-route runs (cells by state, UAVs, footprints, vehicle, deadline).
(function (AC) {
  'use strict';
  const { D, M, COLOURS, UAV_COLOURS, GV_COLOUR, DEADLINE_COLOUR, gd, panel, label, view,
          arr, column, nanToNull, thin, lastAtOrBefore, upperBound, interpRow, fmt, axes,
          redrawTraces, addTiles, setupControls, setTime } = AC;
  // ------------------------------------------------------------------ known-route runs
  function knownView() {
    const L = M.layer, cells = AC.cellLayer(), n = cells.n;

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
    // the camera's own footprint around the planned (effective) one: the tracking/wind margin
    const camHalf = M.camera_footprint_m > M.footprint_m ? 0.5 * M.camera_footprint_m : 0;
    uavs.forEach((rows, u) => {
      const c = UAV_COLOURS[u % 6];
      const who = M.uavs > 1 ? 'UAV ' + (u + 1) : 'UAV';
      traces.push({ x: [], y: [], mode: 'lines', line: { color: c, width: 2 }, name: who + ' flown', hoverinfo: 'skip' });
      if (camHalf) {
        traces.push({ x: [], y: [], mode: 'lines', line: { color: c, width: 1, dash: 'dash' },
                      name: who + ' camera footprint (margin ' + ((M.camera_footprint_m - M.footprint_m) / 2).toFixed(1) + ' m)',
                      hoverinfo: 'skip' });
      }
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
        const square = (r) => {
          const c = Math.cos(heading), s = Math.sin(heading), fx = [], fy = [];
          for (const [a, b] of [[1, 1], [1, -1], [-1, -1], [-1, 1], [1, 1]]) {
            fx.push(x + (a * r * c - b * r * s) * sx);
            fy.push(y + (a * r * s + b * r * c) * sy);
          }
          return [fx, fy];
        };
        if (camHalf) { const [cx, cy] = square(camHalf); xs.push(cx); ys.push(cy); }
        const [fx, fy] = square(half);
        xs.push(fx); ys.push(fy);
        xs.push([x]); ys.push([y]);
        states.push({ x, y, heading: h });
      });
      return { xs, ys, states, d, g, onRoute };
    }
    function frame(t) {
      const c0 = performance.now();
      const counts = cells.to(t);
      const c1 = performance.now();
      const { xs, ys, states, d, g, onRoute } = moving(t);
      const update = {};
      update['images[' + imageIndex + '].source'] = cells.url();
      const c2 = performance.now();
      view.drawn = Promise.all([Plotly.relayout(gd, update), redrawTraces(xs, ys, dynamic)]);
      const c3 = performance.now();
      view.timing = { cells_ms: c1 - c0, image_ms: c2 - c1, plot_ms: c3 - c2 };
      view.state = {
        t, ...counts, uav: states, gv: onRoute ? { x: g[0], y: g[1] } : null,
        deadline: [[d[0], d[1]], [d[2], d[3]]],
      };
      showPanel(view.state);
      label.textContent = 't = ' + t.toFixed(1) + ' s of ' + M.t_end_s.toFixed(1) + ' s';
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
    view.layerCounts = () => cells.pixels();
    const start = moving(0);  // traces drawn empty would never be drawn by redrawTraces
    dynamic.forEach((i, j) => { traces[i].x = start.xs[j]; traces[i].y = start.ys[j]; });
    Plotly.newPlot(gd, traces, layout, { responsive: true, displaylogo: false, scrollZoom: true }).then(() => {
      setupControls(M.t_end_s, frame, 's');
      setTime(0, false);
      addTiles(L.x0, L.y0, L.x1, L.y1, (count) => { imageIndex = count; frame(AC.now()); });
      view.ready = true;
    });
  }
  AC.kinds.known = knownView;
})(window.aheadcoverViewer);
