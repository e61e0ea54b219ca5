// The interactive time series: each figure's axes are linked inside it by plotly (matches);
// this links the time axis across the figures, so zooming one zooms them all. A figure is
// drawn when it comes near the screen, so the page (and its replay) is ready sooner.
(function () {
  "use strict";
  const figures = JSON.parse(document.getElementById("report-data").textContent).figures;
  const divs = figures.map(f => document.getElementById(f.id));
  let range = null, syncing = false;     // the time axis all figures show (null: the whole run)

  // A zoom on any panel's time axis (xaxis, xaxis2, ...: plotly names the one zoomed, as
  // "xaxisN.range[0]" and "[1]", or "xaxisN.range" when set from code; "autorange" resets).
  function zoomed(e) {
    for (const key of Object.keys(e)) {
      const m = /^(xaxis\d*)\.(range(\[0\])?|autorange)$/.exec(key);
      if (!m) continue;
      if (m[2] === "autorange") return e[key] ? "whole" : undefined;
      return m[3] ? [e[key], e[m[1] + ".range[1]"]] : e[key];
    }
    return undefined;
  }

  function follow(d, e) {
    if (syncing) return;
    const z = zoomed(e);
    if (z === undefined) return;
    range = z === "whole" ? null : z;
    const update = range ? {"xaxis.range": range} : {"xaxis.autorange": true};
    syncing = true;
    Promise.all(divs.filter(o => o !== d && o.dataset.plotted).map(o => Plotly.relayout(o, update)))
      .finally(() => { syncing = false; });
  }

  function draw(k) {
    const div = divs[k], f = figures[k];
    if (div.dataset.drawn) return;
    div.dataset.drawn = "1";
    const layout = Object.assign({}, f.figure.layout);
    if (range) layout.xaxis = Object.assign({}, layout.xaxis, {range: range, autorange: false});
    Plotly.newPlot(div, f.figure.data, layout, {responsive: true, displaylogo: false}).then(() => {
      div.on("plotly_relayout", e => follow(div, e));
      div.dataset.plotted = "1";
    });
  }

  const seen = new IntersectionObserver(entries => entries.forEach(e => {
    if (e.isIntersecting) draw(divs.indexOf(e.target));
  }), {rootMargin: "600px"});
  divs.forEach((div, k) => { div.style.minHeight = (figures[k].figure.layout.height || 450) + "px"; seen.observe(div); });
})();
