// The sweep report (sensorplan.sweep.report): attainment surfaces, hypervolumes, the cameras law, the runs.
(function () {
  "use strict";
  const D = window.SENSORPLAN;
  const config = { responsive: true, displaylogo: false };
  const palette = ["#440154", "#3b528b", "#21918c", "#5ec962", "#b5a300", "#e07b39", "#c0392b", "#7f3c8d", "#11a579",
                   "#3969ac", "#f2b701", "#e73f74"];
  const colourOf = {};
  D.settings.forEach((s, i) => (colourOf[s.label] = palette[i % palette.length]));
  window.sensorplan = { ready: false };

  function esc(s) {
    return String(s).replace(/[&<>"]/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;" })[c]);
  }
  function step(surface) {
    // an attainment surface as a staircase (post): f2 holds until the next f1
    const x = [], y = [];
    surface.forEach((p, i) => {
      if (i > 0) {
        x.push(p[0]);
        y.push(surface[i - 1][1]);
      }
      x.push(p[0]);
      y.push(p[1]);
    });
    return { x: x, y: y };
  }

  const traces = [];
  for (const s of D.settings) {
    const c = colourOf[s.label];
    for (const p of ["25", "50", "75"]) {
      const surface = s.attainment[p] || [];
      if (!surface.length || (p !== "50" && s.runs.length < 2)) continue;
      if (D.three) {
        // three objectives: the median surface's points projected on f1-f2, with their coverage
        if (p !== "50") continue;
        traces.push({
          type: "scatter", mode: "markers", x: surface.map((q) => q[0]), y: surface.map((q) => q[1]),
          legendgroup: s.label, name: `${s.label} (${s.runs.length} run${s.runs.length > 1 ? "s" : ""})`,
          customdata: surface.map((q) => (100 * (1 - q[2])).toFixed(1)),
          marker: { color: c, size: surface.map((q) => 4 + 10 * Math.pow(1 - q[2], 4)), opacity: 0.8 },
          hovertemplate: `${esc(s.label)}: 50 % attainment<br>f1 %{x:.3e} m²<br>f2 %{y:.4g} ${D.unit}` +
            "<br>coverage %{customdata} %<extra></extra>",
        });
        continue;
      }
      const st = step(surface);
      traces.push({
        type: "scatter", mode: "lines", x: st.x, y: st.y, legendgroup: s.label, showlegend: p === "50",
        name: `${s.label} (${s.runs.length} run${s.runs.length > 1 ? "s" : ""})`,
        line: { color: c, width: p === "50" ? 2.5 : 1, dash: p === "50" ? "solid" : "dash" },
        hovertemplate: `${esc(s.label)}: ${p} % attainment<br>f1 %{x:.3e} m²<br>f2 %{y:.4g} ${D.unit}<extra></extra>`,
      });
    }
  }
  for (const r of D.runs) {
    traces.push({
      type: "scatter", mode: "markers", x: r.F.map((f) => f[0]), y: r.F.map((f) => f[1]), legendgroup: r.setting,
      showlegend: false, name: r.name, customdata: r.F.map(() => r.report),
      marker: { color: colourOf[r.setting] || "#666", size: 5, opacity: 0.45 },
      hovertemplate: `run ${esc(r.name)}<br>f1 %{x:.3e} m²<br>f2 %{y:.4g} ${D.unit}` +
        (r.report ? "<br>click: open its report" : "") + "<extra></extra>",
    });
  }
  const grid = { gridcolor: "#eceef2" };
  Plotly.newPlot(
    "fronts",
    traces,
    {
      margin: { l: 70, r: 12, t: 8, b: 52 }, hovermode: "closest",
      xaxis: Object.assign({ type: "log", title: { text: "f1: reconstruction uncertainty [m²] (log scale)" },
                             exponentformat: "power" }, grid),
      yaxis: Object.assign({ type: "log", title: { text: `f2: robot motion [${D.unit}] (log scale)` } }, grid),
      legend: { x: 0.99, xanchor: "right", y: 0.99, bgcolor: "rgba(255,255,255,0.8)" },
    },
    config
  );
  document.getElementById("fronts").on("plotly_click", (ev) => {
    const link = ev.points.length ? ev.points[0].customdata : null;
    if (link) window.location.href = link;
  });

  Plotly.newPlot(
    "hypervolume",
    D.settings.map((s) => ({
      type: "box", name: s.label, y: s.hypervolumes, boxpoints: "all", jitter: 0.3, pointpos: 0,
      legendgroup: s.label, marker: { color: colourOf[s.label] }, line: { color: colourOf[s.label] },
      text: s.runs, hovertemplate: "%{text}: hypervolume %{y:.4f}<extra></extra>",
    })),
    {
      margin: { l: 60, r: 12, t: 8, b: 90 }, showlegend: false,
      yaxis: Object.assign({ title: { text: "hypervolume" } }, grid),
    },
    config
  );

  if (D.cameras_law.length) {
    const law = [];
    D.cameras_law.forEach((g, i) => {
      const c = palette[i % palette.length];
      const n = g.cameras;
      law.push({ type: "scatter", mode: "markers", name: `best f1 (${g.label})`, x: n, y: g.best_f1,
                 marker: { color: c, size: 9 } });
      law.push({ type: "scatter", mode: "lines", name: `c/n, c = ${g.c.toPrecision(3)} (slope ${g.slope.toFixed(2)})`,
                 x: n, y: n.map((v) => g.c / v), line: { color: c, dash: "dash" } });
    });
    Plotly.newPlot(
      "law",
      law,
      {
        margin: { l: 70, r: 12, t: 8, b: 52 },
        xaxis: Object.assign({ type: "log", title: { text: "number of cameras n (log scale)" } }, grid),
        yaxis: Object.assign({ type: "log", title: { text: "best f1 over the seeds [m²]" }, exponentformat: "power" }, grid),
        legend: { x: 0.99, xanchor: "right", y: 0.99, bgcolor: "rgba(255,255,255,0.8)" },
      },
      config
    );
  } else {
    document.getElementById("law-title").textContent = "Accuracy against the number of cameras";
    document.getElementById("law").outerHTML = "<p class='note'>No network.cameras axis in this sweep.</p>";
  }

  const axes = Object.keys(D.axes);
  const rows = [`<tr><th>run</th>${axes.map((a) => `<th>${esc(a)}</th>`).join("")}<th>front size</th><th>report</th></tr>`];
  for (const r of D.runs) {
    rows.push(
      `<tr><td>${esc(r.name)}</td>${axes.map((a) => `<td>${esc(JSON.stringify(r.values[a]))}</td>`).join("")}` +
        `<td class="num">${r.F.length}</td><td>${r.report ? `<a href="${esc(r.report)}">open</a>` : "(no figures)"}</td></tr>`
    );
  }
  for (const name of D.missing) rows.push(`<tr><td>${esc(name)}</td><td colspan="${axes.length + 2}">not finished</td></tr>`);
  document.getElementById("runs").innerHTML = rows.join("");
  document.getElementById("subtitle").textContent =
    `${D.runs.length} finished runs, ${D.settings.length} settings over ${axes.map((a) => `${a} (${D.axes[a].length})`).join(", ")}` +
    (D.missing.length ? `; ${D.missing.length} not finished` : "");
  window.sensorplan.ready = true;
})();
