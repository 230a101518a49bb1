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
    // items without a position (speed, camera) are shown where the UAV is when it reads them
    const px = [], py = [];
    let lx = null, ly = null;
    items.forEach((it, i) => {
      const x = xy[2 * i], y = xy[2 * i + 1];
      if (Number.isFinite(x) && Number.isFinite(y)) { lx = x; ly = y; }
      px.push(lx); py.push(ly);
    });
    const firstAt = px.findIndex((v) => v !== null);
    for (let i = 0; i < firstAt; i++) { px[i] = px[firstAt]; py[i] = py[firstAt]; }
    const xs = [], ys = [], text = [];
    items.forEach((it, i) => {
      const x = xy[2 * i], y = xy[2 * i + 1];
      if (Number.isFinite(x) && Number.isFinite(y)) {
        xs.push(x); ys.push(y); text.push('#' + (i + 1) + ' ' + it.name + ': ' + it.text);
      }
    });
    const SPECIAL = { speed: ['speed change', '#D55E00', 'diamond'],
                      camera_on: ['camera on', '#009E73', 'star'], camera_off: ['camera off', '#009E73', 'x'],
                      wait: ['hold', '#CC79A7', 'square'] };
    const traces = [
      { x: xs, y: ys, mode: 'lines+markers', line: { color: UAV_COLOURS[0], width: 1.5 },
        marker: { size: 5 }, text, hovertemplate: '%{text}<extra></extra>', name: 'mission' },
    ];
    for (const [kind, [what, colour, symbol]] of Object.entries(SPECIAL)) {
      const idx = items.map((it, i) => (it.kind === kind || (kind === 'wait' && it.hold_s > 0) ? i : -1))
        .filter((i) => i >= 0 && px[i] !== null);
      if (!idx.length) continue;
      traces.push({ x: idx.map((i) => px[i]), y: idx.map((i) => py[i]), mode: 'markers', name: what,
                    marker: { size: 11, color: colour, symbol, line: { width: 1, color: '#333' } },
                    text: idx.map((i) => '#' + (i + 1) + ' ' + items[i].text),
                    hovertemplate: '%{text}<extra></extra>' });
    }
    traces.push({ x: [px[0]], y: [py[0]], mode: 'markers', name: 'current item', hoverinfo: 'skip',
                  marker: { size: 16, color: '#D55E00', symbol: 'circle-open', line: { width: 3 } } });
    const current = traces.length - 1;
    let rowsHtml = '<table><tr><th>#</th><th>command</th><th>what</th></tr>';
    items.forEach((it, i) => {
      rowsHtml += '<tr id="item-' + i + '"><td class="n">' + (i + 1) + '</td><td>' + it.name +
        '</td><td>' + it.text + '</td></tr>';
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
      view.drawn = redrawTraces([[px[i]]], [[py[i]]], [current]);
      view.state = { item: i, kind: items[i].kind, command: items[i].command, name: items[i].name,
                     text: items[i].text, marker: px[i] === null ? null : { x: px[i], y: py[i] },
                     x: has ? x : null, y: has ? y : null, t: Number.isFinite(times[i]) ? times[i] : null };
      label.textContent = 'item ' + (i + 1) + ' of ' + items.length + ': ' + items[i].name + ', ' + items[i].text;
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
