// aheadcover view: unknown-route runs (thesis ch. 4): the GV's past, the set of possible
// deadlines (nearest sampled time) and its bounds, the arc policy's UAV and footprint, the cells.
(function (AC) {
  'use strict';
  const { D, M, COLOURS, UAV_COLOURS, GV_COLOUR, DEADLINE_COLOUR, gd, panel, label, view,
          arr, column, nanToNull, thin, lastAtOrBefore, upperBound, interpRow, fmt, axes,
          redrawTraces, addTiles, setupControls, setTime } = AC;
  const SET_COLOUR = '#7B3294', BOUND_COLOUR = '#333333', ARC_COLOUR = '#56B4E9';
  const sx = D.scale[0], sy = D.scale[1];

  // A circular arc of radius r [m] around (cx, cy) from angle a0 to a1 [rad], in plot units.
  function arc(cx, cy, r, a0, a1, pts) {
    const xs = [], ys = [];
    if (!(r > 0) || !Number.isFinite(cx) || !Number.isFinite(cy)) return [[null], [null]];
    for (let j = 0; j <= pts; j++) {
      const a = a0 + (a1 - a0) * j / pts;
      xs.push(cx + r * Math.cos(a) * sx); ys.push(cy + r * Math.sin(a) * sy);
    }
    return [xs, ys];
  }

  function unknownView() {
    const B = M.bounds, S = M.summary || {};
    // the UAV's trail: about four passes of the arc (one pass while the GV advances f)
    const TRAIL_S = Math.max(10, 4 * B.footprint_m / B.gv_max_speed_mps);
    const cells = AC.cellLayer();
    view.layerCounts = () => cells.pixels();
    const uav = arr('uav0_rows'), cmd = arr('cmd0_rows');
    const gvTrack = arr('gv_track'), gvHeading = arr('gv_heading_rad'), deadline = arr('deadline_track');
    const setXY = arr('deadline_set_xy'), setStart = arr('deadline_set_start'), setTrack = arr('deadline_set_track');
    const route = arr('route_xy'), premap = arr('premap_xy');
    const traces = [
      { x: column(route, 0), y: column(route, 1), mode: 'lines', line: { color: '#777', width: 1, dash: 'dash' },
        name: 'route (unknown to the planner)', hoverinfo: 'skip' },
      { x: column(premap, 0), y: column(premap, 1), mode: 'lines', line: { color: '#999', width: 1, dash: 'dot' },
        name: 'premapped disc R + f/2', hoverinfo: 'skip' },
    ];
    const dynamicStart = traces.length;
    traces.push(
      { x: [], y: [], mode: 'lines', line: { color: SET_COLOUR, width: 2 }, fill: 'toself',
        fillcolor: 'rgba(123,50,148,0.07)', name: 'possible deadlines (boundary)', hoverinfo: 'skip' },
      { x: [], y: [], mode: 'lines', line: { color: BOUND_COLOUR, width: 1.2, dash: 'dash' },
        name: 'upper bound r_D̄ = ' + fmt(B.r_upper_m, 0) + ' m (4.7)', hoverinfo: 'skip' },
      { x: [], y: [], mode: 'lines', line: { color: BOUND_COLOUR, width: 1.2 },
        name: B.r_lower_m ? 'lower bound r_D = ' + fmt(B.r_lower_m, 0) + ' m ' + B.r_lower_form : 'lower bound r_D: undefined',
        hoverinfo: 'skip' },
      { x: [], y: [], mode: 'lines', line: { color: ARC_COLOUR, width: 1.5, dash: 'dot' },
        name: 'arc R = ' + fmt(B.arc_radius_m, 0) + ' m', hoverinfo: 'skip' },
      { x: [], y: [], mode: 'lines', line: { color: DEADLINE_COLOUR, width: 3 }, name: 'actual deadline',
        hoverinfo: 'skip' },
      { x: [], y: [], mode: 'lines', line: { color: GV_COLOUR, width: 2 }, name: 'GV past', hoverinfo: 'skip' },
      { x: [], y: [], mode: 'markers', marker: { color: GV_COLOUR, size: 12, symbol: 'square' },
        name: 'vehicle', hovertemplate: 'vehicle<extra></extra>' },
      { x: [], y: [], mode: 'lines', line: { color: '#882255', width: 1, dash: 'dot' },
        name: 'commanded, last ' + TRAIL_S.toFixed(0) + ' s', hoverinfo: 'skip', opacity: 0.7,
        showlegend: !!cmd },
      { x: [], y: [], mode: 'lines', line: { color: UAV_COLOURS[0], width: 1.2 },
        name: 'UAV flown, last ' + TRAIL_S.toFixed(0) + ' s', hoverinfo: 'skip', opacity: 0.8 },
      { x: [], y: [], mode: 'lines', fill: 'toself', line: { color: UAV_COLOURS[0], width: 1.5 },
        fillcolor: 'rgba(0,114,178,0.08)', name: 'footprint', hoverinfo: 'skip' },
      { x: [], y: [], mode: 'markers', marker: { color: UAV_COLOURS[0], size: 11, symbol: 'triangle-up' },
        name: 'UAV', hovertemplate: 'UAV<extra></extra>' });
    const dynamic = [];
    for (let i = dynamicStart; i < traces.length; i++) dynamic.push(i);
    const uavTrail = thin(uav, [1, 2], 1e9), gvTrail = thin(gvTrack, [1, 2], 1e9);
    const cmdTrail = cmd ? thin(cmd, [1, 2], 1e9) : null;
    function trail(rows, xy, t) {  // the path over the last TRAIL_S up to t
      if (!rows) return [[null], [null]];
      const k = lastAtOrBefore(rows, t) + 1, k0 = Math.max(0, lastAtOrBefore(rows, t - TRAIL_S) + 1);
      const [x, y] = interpRow(rows, t);
      return [xy[0].slice(k0, k).concat([x]), xy[1].slice(k0, k).concat([y])];
    }
    const half = 0.5 * M.footprint_m;
    let imageIndex = 0;  // the cell layer's image (after the map tiles once they are shown)

    function nearestSample(t) {
      let i = Math.max(0, lastAtOrBefore(setTrack, t));
      if (i + 1 < setTrack.rows && setTrack[(i + 1) * 4] - t < t - setTrack[i * 4]) i += 1;
      return i;
    }
    function gvHeadingAt(t) {
      const i = lastAtOrBefore(gvTrack, t);
      if (i < 0) return gvHeading[0];
      if (i >= gvTrack.rows - 1) return gvHeading[gvTrack.rows - 1];
      const t0 = gvTrack[i * 3], t1 = gvTrack[(i + 1) * 3], u = t1 > t0 ? (t - t0) / (t1 - t0) : 1;
      return gvHeading[i] + u * (gvHeading[i + 1] - gvHeading[i]);
    }
    function metres(ax, ay, bx, by) { return Math.hypot((ax - bx) / sx, (ay - by) / sy); }

    // Where everything that moves is at time t: one (x, y) list per dynamic trace.
    function moving(t) {
      const xs = [], ys = [];
      const i = nearestSample(t);
      const [ti, px, py, ph] = [0, 1, 2, 3].map((j) => setTrack[i * 4 + j]);
      const a = setStart[i], b = setStart[i + 1], setX = [], setY = [];
      for (let r = a; r < b; r++) { setX.push(nanToNull(setXY[2 * r])); setY.push(nanToNull(setXY[2 * r + 1])); }
      xs.push(setX); ys.push(setY);
      const up = arc(px, py, B.r_upper_m, 0, 2 * Math.PI, 180);
      xs.push(up[0]); ys.push(up[1]);
      const lo = arc(px, py, B.r_lower_m, ph - Math.PI / 2, ph + Math.PI / 2, 90);
      xs.push(lo[0]); ys.push(lo[1]);
      const [gx, gy] = interpRow(gvTrack, t), gh = gvHeadingAt(t);
      const ar = arc(gx, gy, B.arc_radius_m, gh - Math.PI / 2, gh + Math.PI / 2, 120);
      xs.push(ar[0]); ys.push(ar[1]);
      const d = interpRow(deadline, t);
      xs.push([d[0], d[2]]); ys.push([d[1], d[3]]);
      const j = lastAtOrBefore(gvTrack, t) + 1;
      xs.push(gvTrail[0].slice(0, j).concat([gx])); ys.push(gvTrail[1].slice(0, j).concat([gy]));
      xs.push([gx]); ys.push([gy]);
      const [ux, uy, uh] = interpRow(uav, t);
      for (const [x, y] of [trail(cmd, cmdTrail, t), trail(uav, uavTrail, t)]) { xs.push(x); ys.push(y); }
      const heading = M.orientation === 'heading' ? uh : 0;
      const c = Math.cos(heading), s = Math.sin(heading), fx = [], fy = [];
      for (const [p, q] of [[1, 1], [1, -1], [-1, -1], [-1, 1], [1, 1]]) {
        fx.push(ux + (p * half * c - q * half * s) * sx); fy.push(uy + (p * half * s + q * half * c) * sy);
      }
      xs.push(fx); ys.push(fy);
      xs.push([ux]); ys.push([uy]);
      const ga = interpRow(gvTrack, t - 0.5), gb = interpRow(gvTrack, t + 0.5);
      const span = Math.min(t + 0.5, M.t_end_s) - Math.max(t - 0.5, 0);
      return {
        xs, ys, uav: { x: ux, y: uy, heading: uh }, gv: { x: gx, y: gy, heading: gh },
        gv_speed_mps: span > 0 ? metres(gb[0], gb[1], ga[0], ga[1]) / span : 0,
        deadline: [[d[0], d[1]], [d[2], d[3]]], distance_m: metres(ux, uy, gx, gy),
        deadline_set: { index: i, t: ti, start: a, points: b - a - 1, gv: { x: px, y: py, heading: ph } },
      };
    }
    function frame(t) {
      const counts = cells.to(t);
      const m = moving(t);
      const update = {};
      update['images[' + imageIndex + '].source'] = cells.url();  // under the tiles, if any
      view.drawn = Promise.all([Plotly.relayout(gd, update), redrawTraces(m.xs, m.ys, dynamic)]);
      const { xs, ys, ...rest } = m;
      view.state = Object.assign({ t }, rest, counts);
      showPanel(view.state);
      label.textContent = 't = ' + t.toFixed(1) + ' s of ' + M.t_end_s.toFixed(1) + ' s';
    }
    function row(name, value, id) {
      return '<tr><td>' + name + '</td><td class="n"' + (id ? ' id="' + id + '"' : '') + '>' + value + '</td></tr>';
    }
    function showPanel(s) {
      const sw = (c) => '<span class="sw" style="background:rgb(' + c.join(',') + ')"></span>';
      const pct = (v) => (s.total ? (100 * v / s.total).toFixed(2) : '0') + ' %';
      const events = (M.events || []).filter((e) => e.t_s <= s.t).slice(-4);
      panel.innerHTML = '<table>' +
        '<tr><th colspan="2">at t = ' + s.t.toFixed(1) + ' s</th></tr>' +
        row('GV speed', fmt(s.gv_speed_mps, 2) + ' m/s') +
        row('UAV–GV distance', fmt(s.distance_m, 1) + ' m', 'n-distance') +
        row('deadline set drawn at', 't = ' + s.deadline_set.t.toFixed(1) + ' s') +
        row(sw(COLOURS.seen) + 'seen in time', s.seen.toLocaleString('en') + ' (' + pct(s.seen) + ')', 'n-seen') +
        row(sw(COLOURS.late) + 'expired, seen later', s.late.toLocaleString('en'), 'n-late') +
        row(sw(COLOURS.never) + 'expired, never seen', s.never.toLocaleString('en'), 'n-never') +
        row(sw(COLOURS.pending) + 'not yet due', s.pending.toLocaleString('en'), 'n-pending') +
        row('smallest margin so far', fmt(s.min_slack_s, 1) + ' s') +
        '<tr><th colspan="2">possible deadlines (ch. 4)</th></tr>' +
        row('d_map, w, f', fmt(B.d_map_m, 0) + ', ' + fmt(B.width_m, 0) + ', ' + fmt(B.footprint_m, 0) + ' m') +
        row('GV turning radius ρ', fmt(B.rho_m, 0) + ' m') +
        '<tr><td colspan="2"><small>ρ: ' + B.rho_source + '</small></td></tr>' +
        row('lower bound r_D ' + (B.r_lower_m ? B.r_lower_form : ''), B.r_lower_m ? fmt(B.r_lower_m, 1) + ' m' : 'undefined') +
        row('set: nearest forward extent', B.r_set_forward_min_m ? fmt(B.r_set_forward_min_m, 1) + ' m' : '–') +
        row('set: farthest point', fmt(B.r_set_max_m, 1) + ' m') +
        row('upper bound r_D̄ (4.7)', fmt(B.r_upper_m, 1) + ' m') +
        row('set: width', fmt(B.deadline_set_width_m, 1) + ' m') +
        row('arc radius R = r_D̄ + 3f/2', fmt(B.arc_radius_m, 1) + ' m') +
        '<tr><th colspan="2">the run</th></tr>' +
        row('UAV speed', fmt(M.uav_speeds_mps[0], 2) + ' m/s') +
        row('GV speed bound', fmt(B.gv_max_speed_mps, 2) + ' m/s') +
        row('gap-free arc-policy speed', fmt(B.gap_free_uav_speed_mps, 1) + ' m/s') +
        row('necessary (set width · v / f)', fmt(B.necessary_uav_speed_mps, 1) + ' m/s') +
        row('seen in time at the end', (100 * (S.coverage_fraction || 0)).toFixed(3) + ' %') +
        (M.commanded ? row('commanded, in time', (100 * (S.commanded_coverage_fraction || 0)).toFixed(3) + ' %') : '') +
        row('cells scored, premapped', (S.cells_total || 0).toLocaleString('en') + ', ' + (S.cells_premapped || 0).toLocaleString('en')) +
        row('UAV at most from the GV', fmt(S.max_uav_gv_distance_m, 0) + ' m') +
        row('UAV flew', fmt((S.uav_distance_m || 0) / 1000, 2) + ' km') +
        row('events', String(M.events_total || 0)) +
        events.map((e) => '<tr><td colspan="2"><small>' + e.t_s.toFixed(1) + ' s ' + e.kind + ': ' +
                                e.message.replace(/&/g, '&amp;').replace(/</g, '&lt;') + '</small></td></tr>').join('') +
        '</table>';
    }
    // The view holds everything the run ever draws: the cells, the route, every deadline set,
    // the UAV's path.
    function extent() {
      let x0 = Math.min(cells.box.x0, cells.box.x1), x1 = Math.max(cells.box.x0, cells.box.x1);
      let y0 = Math.min(cells.box.y0, cells.box.y1), y1 = Math.max(cells.box.y0, cells.box.y1);
      const all = [[setXY, 0], [route, 0], [premap, 0], [uav, 1]].concat(cmd ? [[cmd, 1]] : []);
      for (const [a, c] of all) {
        for (let r = 0; r < a.rows; r++) {
          const x = a[r * a.cols + c], y = a[r * a.cols + c + 1];
          if (!Number.isFinite(x) || !Number.isFinite(y)) continue;
          if (x < x0) x0 = x; if (x > x1) x1 = x; if (y < y0) y0 = y; if (y > y1) y1 = y;
        }
      }
      const mx = 0.03 * (x1 - x0), my = 0.03 * (y1 - y0);
      return [x0 - mx, x1 + mx, y0 - my, y1 + my];
    }
    const layout = axes();
    layout.images = [cells.image];
    const [ex0, ex1, ey0, ey1] = extent();
    layout.xaxis.range = [ex0, ex1];
    layout.yaxis.range = [ey0, ey1];
    layout.legend.font = { size: 11 };
    const start = moving(0);  // traces drawn empty would never be drawn by redrawTraces
    dynamic.forEach((i, j) => { traces[i].x = start.xs[j]; traces[i].y = start.ys[j]; });
    Plotly.newPlot(gd, traces, layout, { responsive: true, displaylogo: false, scrollZoom: true }).then(() => {
      setupControls(M.t_end_s, frame, 's');
      setTime(0, false);
      addTiles(ex0, ey0, ex1, ey1, (count) => { imageIndex = count; frame(AC.now()); });
      view.ready = true;
    });
  }
  AC.kinds.unknown = unknownView;
})(window.aheadcoverViewer);
