// The interactive time series: each figure's axes are linked inside it by plotly (matches);
// this links the time axis across the figures, so zooming one zooms them all.
(function () {
  "use strict";
  const figures = JSON.parse(document.getElementById("report-data").textContent).figures;
  const divs = figures.map(f => {
    const div = document.getElementById(f.id);
    Plotly.newPlot(div, f.figure.data, f.figure.layout, {responsive: true, displaylogo: false});
    return div;
  });
  let syncing = false;
  divs.forEach(d => d.on("plotly_relayout", e => {
    if (syncing) return;
    let update = null;
    if ("xaxis.range[0]" in e) update = {"xaxis.range": [e["xaxis.range[0]"], e["xaxis.range[1]"]]};
    else if (e["xaxis.autorange"]) update = {"xaxis.autorange": true};
    if (!update) return;
    syncing = true;
    Promise.all(divs.filter(o => o !== d).map(o => Plotly.relayout(o, update))).finally(() => { syncing = false; });
  }));
})();
