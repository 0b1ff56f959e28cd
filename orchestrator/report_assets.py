"""The stylesheet and the drawing script of the HTML reports (orchestrator/report_html.py, the run
report; orchestrator/report_sweep.py, the sweep report), written into every page by
orchestrator/report_page.py.

The script reads the page's JSON block (``report-data``): ``time_figures`` (a run's time histories,
mean line and min-max band per series, event marks, a linear/log button) and ``scatter_figures``
(ready-made plotly traces of a sweep), draws each plot when it comes near the window, sets
``REPORT_PLOTS`` / ``REPORT_DRAW_ALL()`` / ``REPORT_READY`` for tools/report_browser.py and makes
``table.sortable`` sortable by a click on a heading.
"""

CSS = """
body{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:0 auto;max-width:1280px;padding:1em 1.5em;color:#222}
h1{font-size:1.5em;margin:.3em 0}h2{font-size:1.2em;margin-top:1.5em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;font-size:.9em;margin:.4em 0}td,th{border:1px solid #ddd;padding:.25em .6em;text-align:left;vertical-align:top}
th{background:#f3f3f3}table.kv td:first-child{font-weight:600;background:#fafafa}
.status{display:inline-block;padding:.15em .6em;border-radius:.3em;font-weight:600}
.ok,.goal{background:#dff3df}.failure,.error{background:#fbdcdc}.warning,.gated{background:#fff0cc}.interrupted{background:#e6e6e6}
.failbox{border:2px solid #c62828;background:#fff4f4;padding:.6em 1em;margin:1em 0}
.plot{width:100%;height:420px}.grid{display:grid;grid-template-columns:repeat(auto-fit,minmax(560px,1fr));gap:.5em}
.override{background:#fff7d6}.muted{color:#777}pre{white-space:pre-wrap;font-size:.85em;max-height:20em;overflow:auto;background:#f7f7f7;padding:.5em}
.wide{overflow-x:auto}th.sortable{cursor:pointer}th.sortable:after{content:" ⇅";color:#aaa}
"""

JS = r"""
(function(){
  var D = JSON.parse(document.getElementById('report-data').textContent);
  var C = ['#1f77b4','#ff7f0e','#2ca02c','#d62728','#9467bd','#8c564b','#e377c2','#7f7f7f'];
  function rgba(hex, a){var n=parseInt(hex.slice(1),16);return 'rgba('+(n>>16)+','+((n>>8)&255)+','+(n&255)+','+a+')';}
  var EV = {failure:'#c62828', stop:'#555', goal:'#2e7d32', warning:'#ef6c00', resumed:'#1565c0'};
  function marks(events){
    var shapes=[], notes=[];
    (events||[]).forEach(function(e){
      shapes.push({type:'line', xref:'x', yref:'paper', x0:e.x, x1:e.x, y0:0, y1:1, name:e.kind,
                   line:{color:EV[e.kind]||'#555', width:e.kind=='failure'?2.5:1.5, dash:e.kind=='warning'?'dot':'dash'}});
      notes.push({x:e.x, xref:'x', yref:'paper', y:1, yanchor:'bottom', text:e.label, showarrow:false,
                  font:{size:10, color:EV[e.kind]||'#555'}, hovertext:e.text});
    });
    return [shapes, notes];
  }
  function logButtons(log){
    return [{type:'buttons', direction:'left', x:0, xanchor:'left', y:1.13, yanchor:'bottom', showactive:true,
             active: log?1:0, pad:{r:2,t:2,b:2,l:2}, font:{size:10},
             buttons:[{label:'linear', method:'relayout', args:['yaxis.type','linear']},
                      {label:'log', method:'relayout', args:['yaxis.type','log']}]}];
  }
  var cfg = {responsive:true, displaylogo:false, scrollZoom:true};
  // plots are drawn when they come near the window (a long page stays responsive while it loads);
  // REPORT_DRAW_ALL() draws the others at once (screenshots, tests)
  var pending = {};
  window.REPORT_PLOTS = 0;
  function later(id, draw){ pending[id] = function(){ delete pending[id]; draw(); window.REPORT_PLOTS++; }; }
  window.REPORT_DRAW_ALL = function(){ Object.keys(pending).forEach(function(id){ pending[id](); }); return window.REPORT_PLOTS; };
  (D.time_figures||[]).forEach(function(f){ later(f.id, function(){
    var traces=[];
    f.series.forEach(function(s, i){
      var col = C[i % C.length], d = D.series[s.key];
      if (d.lo) {
        traces.push({x:D.x, y:d.lo, mode:'lines', line:{width:0, color:col}, showlegend:false, hoverinfo:'skip', legendgroup:s.key, type:'scatter'});
        traces.push({x:D.x, y:d.hi, mode:'lines', line:{width:0, color:col}, fill:'tonexty', fillcolor:rgba(col,0.22),
                     showlegend:false, hoverinfo:'skip', legendgroup:s.key, type:'scatter', name:s.label+' min–max'});
      }
      traces.push({x:D.x, y:d.m, mode:'lines', name:s.label, line:{color:col, width:1.4}, legendgroup:s.key, type:'scatter',
                   hovertemplate:s.label+' = %{y:.5g}<br>'+D.xlabel+' %{x:.6g}<extra></extra>'});
    });
    var m = marks(D.events);
    var layout = {title:{text:f.title, font:{size:14}}, margin:{l:70,r:20,t:60,b:50}, hovermode:'closest',
                  xaxis:{title:{text:D.xlabel}}, yaxis:{title:{text:f.ylabel}, type:f.log?'log':'linear', exponentformat:'power'},
                  shapes:m[0], annotations:m[1], updatemenus:logButtons(f.log), legend:{orientation:'h', y:-0.18}};
    Plotly.newPlot(f.id, traces, layout, cfg);
  }); });
  (D.scatter_figures||[]).forEach(function(f){ later(f.id, function(){ Plotly.newPlot(f.id, f.traces, f.layout, cfg); }); });
  if ('IntersectionObserver' in window) {
    var io = new IntersectionObserver(function(entries){
      entries.forEach(function(e){ if (e.isIntersecting && pending[e.target.id]) { io.unobserve(e.target); pending[e.target.id](); } });
    }, {rootMargin: '600px 0px'});
    Object.keys(pending).forEach(function(id){ io.observe(document.getElementById(id)); });
  } else {
    window.REPORT_DRAW_ALL();
  }
  // sortable tables: click a header
  Array.prototype.forEach.call(document.querySelectorAll('table.sortable'), function(tb){
    var ths = tb.querySelectorAll('th');
    Array.prototype.forEach.call(ths, function(th, ci){
      th.classList.add('sortable');
      th.addEventListener('click', function(){
        var body = tb.tBodies[0], rows = Array.prototype.slice.call(body.rows);
        var dir = th.dataset.dir == 'asc' ? -1 : 1; th.dataset.dir = dir > 0 ? 'asc' : 'desc';
        rows.sort(function(a, b){
          var x = a.cells[ci].dataset.v !== undefined ? a.cells[ci].dataset.v : a.cells[ci].textContent;
          var y = b.cells[ci].dataset.v !== undefined ? b.cells[ci].dataset.v : b.cells[ci].textContent;
          var nx = parseFloat(x), ny = parseFloat(y);
          if (!isNaN(nx) && !isNaN(ny)) return dir * (nx - ny);
          if (!isNaN(nx)) return -1; if (!isNaN(ny)) return 1;
          return dir * x.localeCompare(y);
        });
        rows.forEach(function(r){ body.appendChild(r); });
      });
    });
  });
  window.REPORT_READY = true;
})();
"""

