// aheadcover view: missions (items in order with their commands).
(function (AC) {
  'use strict';
  const { D, M, COLOURS, UAV_COLOURS, GV_COLOUR, DEADLINE_COLOUR, gd, panel, label, view,
          arr, column, nanToNull, thin, lastAtOrBefore, upperBound, interpRow, fmt, axes,
          redrawTraces, addTiles, setupControls, setTime } = AC;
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
  AC.kinds.mission = missionView;
})(window.aheadcoverViewer);
