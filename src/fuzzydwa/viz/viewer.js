// fuzzydwa episode viewer: plain JavaScript on two canvases, no library (see viewer.py).
(function () {
  'use strict';

  // ---------------------------------------------------------------- errors into the DOM
  var ERRORS = [];
  function report(msg) {
    ERRORS.push(String(msg));
    var el = document.getElementById('errors');
    if (el) { el.textContent = ERRORS.join('\n'); el.hidden = false; }
  }
  window.addEventListener('error', function (e) {
    report((e.message || 'error') + (e.filename ? ' at ' + e.filename + ':' + e.lineno : ''));
  });
  window.addEventListener('unhandledrejection', function (e) {
    var r = e.reason;
    report('unhandled rejection: ' + (r && r.stack ? r.stack : r));
  });

  var $ = function (id) { return document.getElementById(id); };
  var MANIFEST = JSON.parse($('fdwa-manifest').textContent);
  var COLORS = {
    known: '#2b2b2b', newSeen: '#ff7f0e', newUnseen: '#f9dcc0', moving: '#ffd21f',
    movingEdge: '#6b5200', movingPath: '#b8860b', goal: '#1a9641', bad: '#e00000',
    inadmissible: 'rgba(150,150,150,0.45)',
    scan: '#0a9396', track: '#8e24aa', trackFill: 'rgba(142,36,170,0.12)',
    trackEllipse: 'rgba(142,36,170,0.1)'
  };
  // Score colours: a viridis-like ramp, 255 steps (index 0 is "not admissible").
  var RAMP = (function () {
    var stops = [[68, 1, 84], [59, 82, 139], [33, 145, 140], [94, 201, 98], [253, 231, 37]];
    var out = [COLORS.inadmissible];
    for (var i = 1; i < 256; i++) {
      var z = (i - 1) / 254 * (stops.length - 1), k = Math.min(Math.floor(z), stops.length - 2);
      var f = z - k, a = stops[k], b = stops[k + 1];
      out.push('rgba(' + Math.round(a[0] + f * (b[0] - a[0])) + ',' +
               Math.round(a[1] + f * (b[1] - a[1])) + ',' +
               Math.round(a[2] + f * (b[2] - a[2])) + ',0.8)');
    }
    return out;
  })();

  // ---------------------------------------------------------------- data
  function b64bytes(s) {
    var bin = atob(s.trim()), n = bin.length, u = new Uint8Array(n);
    for (var i = 0; i < n; i++) u[i] = bin.charCodeAt(i);
    return u;
  }
  async function inflate(bytes) {
    var stream = new Blob([bytes]).stream().pipeThrough(new DecompressionStream('deflate'));
    return await new Response(stream).arrayBuffer();
  }
  function decode(buf) {
    var hlen = new DataView(buf).getUint32(0, true);
    var header = JSON.parse(new TextDecoder().decode(new Uint8Array(buf, 4, hlen)));
    var base = 4 + hlen; base += (8 - base % 8) % 8;
    var ctor = { f32: Float32Array, i16: Int16Array, i32: Int32Array, u8: Uint8Array };
    var arrays = header.arrays.map(function (a) {
      return new ctor[a[0]](buf, base + a[1], a[2]);
    });
    function resolve(o) {
      if (Array.isArray(o)) return o.map(resolve);
      if (o && typeof o === 'object') {
        if ('$a' in o) return arrays[o.$a];
        var r = {};
        for (var k in o) r[k] = resolve(o[k]);
        return r;
      }
      return o;
    }
    return resolve(header.data);
  }
  var CACHE = {};
  async function loadSeed(seed) {
    if (CACHE[seed]) return CACHE[seed];
    var el = $('fdwa-seed-' + seed);
    if (!el) throw new Error('seed ' + seed + ' is not embedded');
    var d = decode(await inflate(b64bytes(el.textContent)));
    prepare(d);
    CACHE[seed] = d;
    return d;
  }
  function prepare(d) {
    // The map as an image, one pixel per cell (row 0 at the bottom of the world).
    var m = d.map, c = document.createElement('canvas');
    c.width = m.w; c.height = m.h;
    var g = c.getContext('2d'), img = g.createImageData(m.w, m.h), px = img.data;
    var rgb = [[255, 255, 255], hex(COLORS.known), hex(COLORS.newUnseen)];
    for (var iy = 0; iy < m.h; iy++) {
      for (var ix = 0; ix < m.w; ix++) {
        var v = m.cells[iy * m.w + ix], o = ((m.h - 1 - iy) * m.w + ix) * 4, col = rgb[v] || rgb[0];
        px[o] = col[0]; px[o + 1] = col[1]; px[o + 2] = col[2]; px[o + 3] = 255;
      }
    }
    g.putImageData(img, 0, 0);
    m.image = c;
    d.nStates = 1;
    d.planners.forEach(function (p) { d.nStates = Math.max(d.nStates, p.n); });
    d.rows = [{ key: 'v', label: 'v (m/s)' }, { key: 'w', label: 'ω (rad/s)' }];
    if (d.planners.some(function (p) { return p.vy; })) {  // a holonomic robot's sideways speed
      d.rows.push({ key: 'vy', label: 'vy (m/s)' });
    }
    // One row per critic term across planners (dwa's clearance and fuzzy-dwa's dist: "dist").
    d.weight_names.forEach(function (n) {
      var lab = (d.weight_labels && d.weight_labels[n]) || n;
      d.rows.push({ key: 'weight_' + n, label: 'weight ' + lab });
    });
    d.input_names.forEach(function (n) { d.rows.push({ key: 'input_' + n, label: 'input ' + n }); });
    d.strip = null;
  }
  function hex(s) {
    return [parseInt(s.slice(1, 3), 16), parseInt(s.slice(3, 5), 16), parseInt(s.slice(5, 7), 16)];
  }
  function seriesOf(p, key) {
    return (key === 'v' || key === 'w' || key === 'vy') ? (p[key] || null)
      : (p.series[key] || null);
  }

  // ---------------------------------------------------------------- state
  var S = {
    data: null, seed: null, i: 0, playing: false, speed: 1, layout: 'side', focus: 0,
    view: { zoom: 1, cx: null, cy: null }, last: null, timer: 0, counters: {}
  };
  var mapCanvas = $('map'), stripCanvas = $('strip'), slider = $('slider');

  // ---------------------------------------------------------------- map drawing
  function panels(W, H) {
    var d = S.data, n = S.layout === 'side' ? d.planners.length : 1, out = [];
    var w = W / n;
    for (var k = 0; k < n; k++) out.push({ x: k * w, y: 0, w: w, h: H, planner: k });
    return out;
  }
  function transform(pn) {
    var m = S.data.map, mw = m.w * m.res, mh = m.h * m.res, pad = 6, top = 22;
    var fit = Math.min((pn.w - 2 * pad) / mw, (pn.h - pad - top) / mh);
    var s = fit * S.view.zoom;
    var cx = S.view.cx === null ? m.ox + mw / 2 : S.view.cx;
    var cy = S.view.cy === null ? m.oy + mh / 2 : S.view.cy;
    if ($('follow').checked) {  // centre on the panel's robot (overlaid: the focus planner's)
      var fp = S.data.planners[S.layout === 'side' ? pn.planner : S.focus], fi = at(fp, S.i);
      cx = fp.x[fi]; cy = fp.y[fi];
    }
    var px = pn.x + pn.w / 2, py = top + (pn.h - top) / 2;
    return {
      s: s,
      X: function (x) { return px + (x - cx) * s; },
      Y: function (y) { return py - (y - cy) * s; },
      inv: function (sx, sy) { return [cx + (sx - px) / s, cy - (sy - py) / s]; }
    };
  }
  function at(p, i) { return Math.min(i, p.n - 1); }
  // The route planner p held at state i (that of the cycle run from it; the last cycle's at
  // the last state): {r, n, path, sub, cur (current key sub-goal, -1: unknown), since (s)}.
  function routeAt(d, p, i) {
    var R = p.routes;
    if (!R) return p.path ? { r: 0, n: 1, path: p.path, sub: p.subgoals, cur: -1, since: 0 } : null;
    var c = Math.min(at(p, i), R.cur.length - 1), r = 0;
    for (var k = 1; k < R.cycle.length; k++) { if (R.cycle[k] <= c) r = k; else break; }
    return { r: r, n: R.cycle.length,
             path: R.p_xy.subarray(2 * R.p_off[r], 2 * R.p_off[r + 1]),
             sub: R.s_xy.subarray(2 * R.s_off[r], 2 * R.s_off[r + 1]),
             cur: c >= 0 ? R.cur[c] : -1, since: R.cycle[r] * d.dt };
  }

  function drawMap() {
    var d = S.data;
    if (!d) return;
    var dpr = window.devicePixelRatio || 1;
    var W = mapCanvas.clientWidth || 1200;
    var n = S.layout === 'side' ? d.planners.length : 1;
    var aspect = d.map.h / d.map.w;
    var H = Math.max(260, Math.min(720, (W / n) * aspect + 28));
    if (mapCanvas.width !== Math.round(W * dpr) || mapCanvas.height !== Math.round(H * dpr)) {
      mapCanvas.width = Math.round(W * dpr); mapCanvas.height = Math.round(H * dpr);
      mapCanvas.style.height = H + 'px';
    }
    var g = mapCanvas.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.fillStyle = '#fff'; g.fillRect(0, 0, W, H);
    var counters = { robots: 0, obstacles: 0, rollouts: 0, chosen: 0, seen_cells: 0, panels: 0,
                     estimated: 0, tracks: 0, scan_points: 0, route_points: 0,
                     people_goals: 0 };
    S.routes = {};  // the route drawn for each planner: its index and first point
    panels(W, H).forEach(function (pn) {
      counters.panels++;
      g.save();
      g.beginPath(); g.rect(pn.x, pn.y, pn.w, pn.h); g.clip();
      var T = transform(pn);
      var shown = S.layout === 'side' ? [pn.planner] : d.planners.map(function (_, k) { return k; });
      var knower = S.layout === 'side' ? pn.planner : S.focus;
      drawStatic(g, T, d, knower, counters);
      drawObstacles(g, T, d, knower, counters);
      shown.forEach(function (k) { drawPlanner(g, T, d, k, k === knower, counters); });
      drawGoal(g, T, d);
      g.restore();
      g.fillStyle = '#222'; g.font = '13px system-ui,sans-serif'; g.textBaseline = 'top';
      g.fillText(panelTitle(d, S.layout === 'side' ? pn.planner : -1), pn.x + 6, 4);
      if (pn.x > 0) {
        g.strokeStyle = '#ccc'; g.lineWidth = 1;
        g.beginPath(); g.moveTo(pn.x + 0.5, 0); g.lineTo(pn.x + 0.5, H); g.stroke();
      }
    });
    S.counters = counters;
  }
  function panelTitle(d, k) {
    var t = (S.i * d.dt).toFixed(1) + ' s';
    if (k < 0) return 'seed ' + d.seed + ' · t = ' + t + ' · all planners';
    var p = d.planners[k], i = at(p, S.i);
    var s = p.name + ' (' + p.outcome.replace(/_/g, ' ') + ') · v ' + p.v[i].toFixed(2) +
      ' m/s · ω ' + p.w[i].toFixed(2) + ' rad/s';
    var rt = routeAt(d, p, S.i);
    if (rt && rt.n > 1) s += ' · route ' + (rt.r + 1) + '/' + rt.n + ' (since ' + rt.since.toFixed(1) + ' s)';
    if (p.mode[i] !== 0) s += ' · recovery';
    if (!p.ok[i]) s += ' · no admissible sample';
    if (S.i >= p.n - 1 && S.i > 0) s += ' · ended';
    return s;
  }
  function drawStatic(g, T, d, knower, counters) {
    var m = d.map;
    g.imageSmoothingEnabled = false;
    g.drawImage(m.image, T.X(m.ox), T.Y(m.oy + m.h * m.res), m.w * m.res * T.s, m.h * m.res * T.s);
    var p = d.planners[knower], cells = p.seen.cells, step = p.seen.step, r = m.res;
    g.fillStyle = COLORS.newSeen;
    var size = Math.max(r * T.s, 1);
    for (var j = 0; j < step.length; j++) {
      if (step[j] > S.i) continue;
      var x = m.ox + cells[2 * j] * r, y = m.oy + (cells[2 * j + 1] + 1) * r;
      g.fillRect(T.X(x), T.Y(y), size, size);
      counters.seen_cells++;
    }
  }
  function drawObstacles(g, T, d, knower, counters) {
    // People who react (a crowd) walk differently for each planner: its own track, if any.
    var o = d.obstacles, own = d.planners[knower].obstacles_xy;
    if (!o.k) return;
    if (own) o = { k: o.k, n: d.planners[knower].n, size: o.size, square: o.square, xy: own };
    var i = Math.min(S.i, o.n - 1);
    g.setLineDash([2, 3]); g.strokeStyle = COLORS.movingPath; g.lineWidth = 1;
    for (var q = 0; q < o.k; q++) {
      g.beginPath();
      var stride = Math.max(1, Math.floor(o.n / 400));
      for (var s = 0; s < o.n; s += stride) {
        var b = (s * o.k + q) * 2;
        if (s === 0) g.moveTo(T.X(o.xy[b]), T.Y(o.xy[b + 1]));
        else g.lineTo(T.X(o.xy[b]), T.Y(o.xy[b + 1]));
      }
      g.stroke();
    }
    g.setLineDash([]);
    for (q = 0; q < o.k; q++) {
      var a = (i * o.k + q) * 2, x = o.xy[a], y = o.xy[a + 1], sz = o.size[q];
      g.fillStyle = COLORS.moving; g.strokeStyle = COLORS.movingEdge; g.lineWidth = 1.2;
      g.beginPath();
      if (o.square[q]) g.rect(T.X(x - sz), T.Y(y + sz), 2 * sz * T.s, 2 * sz * T.s);
      else g.arc(T.X(x), T.Y(y), sz * T.s, 0, 2 * Math.PI);
      g.fill(); g.stroke();
      counters.obstacles++;
    }
    var goals = d.obstacles.goal;  // a person's goal: a small cross
    if (!goals) return;
    g.strokeStyle = COLORS.movingEdge; g.lineWidth = 1.5;
    for (q = 0; q < o.k; q++) {
      if (!goals[q]) continue;
      var gx = T.X(goals[q][0]), gy = T.Y(goals[q][1]), h = 4;
      g.beginPath();
      g.moveTo(gx - h, gy - h); g.lineTo(gx + h, gy + h);
      g.moveTo(gx - h, gy + h); g.lineTo(gx + h, gy - h);
      g.stroke();
      counters.people_goals++;
    }
  }
  function chosenArc(d, p, i) {
    // The command applied from state i (recorded at i + 1), rolled out like the planner does.
    var j = Math.min(i + 1, p.n - 1), v = p.v[j], w = p.w[j];
    var x = p.x[i], y = p.y[i], th = p.theta[i], pts = [[x, y]];
    if (i >= p.n - 1) return pts;
    for (var k = 0; k < d.steps; k++) {
      x += v * Math.cos(th) * d.dt; y += v * Math.sin(th) * d.dt; th += w * d.dt;
      pts.push([x, y]);
    }
    return pts;
  }
  function drawPlanner(g, T, d, k, focus, counters) {
    var p = d.planners[k], i = at(p, S.i), x = p.x[i], y = p.y[i], th = p.theta[i];
    var show = {
      path: $('show-path').checked, trail: $('show-trail').checked,
      sensor: $('show-sensor').checked, rollouts: $('show-rollouts').checked,
      perception: !$('show-perception') || $('show-perception').checked
    };
    var rt = show.path ? routeAt(d, p, i) : null;
    if (rt) {  // the route held at this time, its key sub-goals, the current one ringed
      var path = rt.path, sub = rt.sub;
      g.strokeStyle = p.color; g.globalAlpha = 0.55; g.lineWidth = 1.5; g.setLineDash([6, 4]);
      g.beginPath();
      for (var j = 0; j < path.length; j += 2) {
        if (j === 0) g.moveTo(T.X(path[j]), T.Y(path[j + 1]));
        else g.lineTo(T.X(path[j]), T.Y(path[j + 1]));
      }
      g.stroke(); g.setLineDash([]); g.globalAlpha = 1;
      counters.route_points += path.length / 2;
      S.routes[k] = { index: rt.r, of: rt.n, since: rt.since, cur: rt.cur,
                      first: path.length ? [path[0], path[1]] : null };
      if (sub) {
        g.fillStyle = p.color;
        for (j = 0; j < sub.length; j += 2) {
          var sx = T.X(sub[j]), sy = T.Y(sub[j + 1]), h = j / 2 === rt.cur ? 8 : 5;
          g.beginPath(); g.moveTo(sx, sy - h); g.lineTo(sx + h, sy); g.lineTo(sx, sy + h);
          g.lineTo(sx - h, sy); g.closePath(); g.fill();
          if (h > 5) { g.strokeStyle = '#000'; g.lineWidth = 1.5; g.stroke(); }
        }
      }
    }
    if (show.trail) {
      g.strokeStyle = p.color; g.lineWidth = 2;
      g.beginPath();
      for (j = 0; j <= i; j++) {
        if (j === 0) g.moveTo(T.X(p.x[0]), T.Y(p.y[0]));
        else g.lineTo(T.X(p.x[j]), T.Y(p.y[j]));
      }
      g.stroke();
    }
    if (show.sensor) {
      g.strokeStyle = p.color; g.globalAlpha = 0.5; g.lineWidth = 1; g.setLineDash([4, 4]);
      g.beginPath(); g.arc(T.X(x), T.Y(y), d.sensor_range * T.s, 0, 2 * Math.PI); g.stroke();
      g.setLineDash([]); g.globalAlpha = 1;
    }
    var R = p.rollouts;
    if (show.rollouts && focus && R && i < p.n - 1 && i + 1 < R.off.length) {
      var a = R.off[i], b = R.off[i + 1], K = R.k;
      g.lineWidth = 1;
      for (var pass = 0; pass < 2; pass++) {  // inadmissible first, then by score
        for (var r = a; r < b; r++) {
          var sc = R.score[r];
          if ((pass === 0) !== (sc === 0)) continue;
          g.strokeStyle = RAMP[sc];
          g.beginPath(); g.moveTo(T.X(x), T.Y(y));
          for (var q = 0; q < K; q++) {
            var o = (r * K + q) * 2;
            g.lineTo(T.X(x + R.xy[o] / 100), T.Y(y + R.xy[o + 1] / 100));
          }
          g.stroke();
          counters.rollouts++;
        }
      }
      var best = R.best[i];
      if (best >= 0) {  // the highest-scoring sample's end point (what the planner chose)
        var e = ((a + best) * K + K - 1) * 2;
        g.strokeStyle = '#000'; g.lineWidth = 1.5;
        g.beginPath(); g.arc(T.X(x + R.xy[e] / 100), T.Y(y + R.xy[e + 1] / 100), 4, 0, 2 * Math.PI);
        g.stroke();
      }
    }
    if (show.perception && focus && p.perception) drawPerception(g, T, p.perception, p, i, counters);
    var arc = chosenArc(d, p, i);
    if (arc.length > 1) {
      g.strokeStyle = p.color; g.lineWidth = 3.5;
      g.beginPath(); g.moveTo(T.X(arc[0][0]), T.Y(arc[0][1]));
      for (j = 1; j < arc.length; j++) g.lineTo(T.X(arc[j][0]), T.Y(arc[j][1]));
      g.stroke();
      counters.chosen++;
    }
    var ti = Math.min(i + 1, p.n - 1), tx = p.target_x[ti], ty = p.target_y[ti];
    if (isFinite(tx) && isFinite(ty)) {
      var X = T.X(tx), Y = T.Y(ty);
      g.strokeStyle = p.color; g.lineWidth = 2;
      g.beginPath(); g.moveTo(X - 5, Y - 5); g.lineTo(X + 5, Y + 5);
      g.moveTo(X - 5, Y + 5); g.lineTo(X + 5, Y - 5); g.stroke();
    }
    var ended = S.i >= p.n - 1 && S.i > 0, touching = p.clearance[i] < 0;
    g.beginPath();
    if (d.footprint) {  // a convex polygon in the body frame (x forward)
      var c = Math.cos(th), sn = Math.sin(th);
      d.footprint.forEach(function (v, q) {
        var X = T.X(x + c * v[0] - sn * v[1]), Y = T.Y(y + sn * v[0] + c * v[1]);
        if (q === 0) g.moveTo(X, Y); else g.lineTo(X, Y);
      });
      g.closePath();
    } else g.arc(T.X(x), T.Y(y), Math.max(d.radius * T.s, 2), 0, 2 * Math.PI);
    g.globalAlpha = ended ? 0.15 : 0.35; g.fillStyle = p.color; g.fill(); g.globalAlpha = 1;
    g.strokeStyle = touching ? COLORS.bad : p.color; g.lineWidth = touching ? 3 : 1.8;
    g.stroke();
    g.beginPath(); g.moveTo(T.X(x), T.Y(y));
    g.lineTo(T.X(x + d.radius * Math.cos(th)), T.Y(y + d.radius * Math.sin(th)));
    g.strokeStyle = '#000'; g.lineWidth = 1.5; g.stroke();
    counters.robots++;
    if (show.perception && p.est) drawEstimate(g, T, d, p, i, counters);
  }
  // What the planner was told in the cycle run from state i (runs with realism): the lidar
  // returns, the reported obstacles with their velocity (1 s) and 2-sigma ellipse.
  function drawPerception(g, T, P, p, i, counters) {
    if (i + 1 >= P.t_off.length) return;  // the last state: no cycle ran from it
    var S_ = P.scan;
    if (S_ && i + 1 < S_.off.length) {
      var x0 = p.x[i], y0 = p.y[i], dot = 2;
      g.fillStyle = COLORS.scan;
      for (var r = S_.off[i]; r < S_.off[i + 1]; r++) {
        g.fillRect(T.X(x0 + S_.xy[2 * r] / 100) - dot / 2, T.Y(y0 + S_.xy[2 * r + 1] / 100) - dot / 2,
                   dot, dot);
        counters.scan_points++;
      }
    }
    g.font = '10px system-ui,sans-serif'; g.textBaseline = 'bottom'; g.textAlign = 'left';
    for (var k = P.t_off[i]; k < P.t_off[i + 1]; k++) {
      var x = P.t_xy[2 * k], y = P.t_xy[2 * k + 1], X = T.X(x), Y = T.Y(y);
      var a = P.t_ell[3 * k], b = P.t_ell[3 * k + 1], ang = P.t_ell[3 * k + 2];
      if (a > 0) {  // the y axis points down on the canvas: the angle turns the other way
        g.fillStyle = COLORS.trackEllipse; g.strokeStyle = COLORS.track; g.lineWidth = 0.8;
        g.beginPath(); g.ellipse(X, Y, Math.max(a * T.s, 1), Math.max(b * T.s, 1), -ang, 0, 2 * Math.PI);
        g.fill(); g.setLineDash([2, 3]); g.stroke(); g.setLineDash([]);
      }
      var R = Math.max(P.t_size[k] * T.s, 2);
      g.strokeStyle = COLORS.track; g.fillStyle = COLORS.trackFill; g.lineWidth = 1.5;
      g.beginPath(); g.arc(X, Y, R, 0, 2 * Math.PI); g.fill(); g.stroke();
      var vx = P.t_v[2 * k], vy = P.t_v[2 * k + 1];
      if (isFinite(vx) && isFinite(vy) && Math.hypot(vx, vy) > 1e-3) arrow(g, X, Y, T.X(x + vx), T.Y(y + vy));
      g.fillStyle = COLORS.track;
      g.fillText(String(P.t_id[k]), X + R * 0.75 + 2, Y - R * 0.75);
      counters.tracks++;
    }
  }
  function arrow(g, x0, y0, x1, y1) {
    var L = Math.hypot(x1 - x0, y1 - y0), h = Math.min(7, 0.4 * L), a = Math.atan2(y1 - y0, x1 - x0);
    g.beginPath(); g.moveTo(x0, y0); g.lineTo(x1, y1);
    g.moveTo(x1 - h * Math.cos(a - 0.45), y1 - h * Math.sin(a - 0.45)); g.lineTo(x1, y1);
    g.lineTo(x1 - h * Math.cos(a + 0.45), y1 - h * Math.sin(a + 0.45));
    g.stroke();
  }
  // The pose estimate the planner was given at state i: a hollow dashed footprint.
  function drawEstimate(g, T, d, p, i, counters) {
    var x = p.est.x[i], y = p.est.y[i], th = p.est.theta[i];
    if (!isFinite(x) || !isFinite(y) || !isFinite(th)) return;
    g.beginPath();
    if (d.footprint) {
      var c = Math.cos(th), sn = Math.sin(th);
      d.footprint.forEach(function (v, q) {
        var X = T.X(x + c * v[0] - sn * v[1]), Y = T.Y(y + sn * v[0] + c * v[1]);
        if (q === 0) g.moveTo(X, Y); else g.lineTo(X, Y);
      });
      g.closePath();
    } else g.arc(T.X(x), T.Y(y), Math.max(d.radius * T.s, 2), 0, 2 * Math.PI);
    g.setLineDash([3, 2]); g.strokeStyle = p.color; g.lineWidth = 1.6; g.stroke();
    g.setLineDash([]);
    g.beginPath(); g.moveTo(T.X(x), T.Y(y));
    g.lineTo(T.X(x + d.radius * Math.cos(th)), T.Y(y + d.radius * Math.sin(th)));
    g.strokeStyle = p.color; g.lineWidth = 1.5; g.stroke();
    counters.estimated++;
  }
  function drawGoal(g, T, d) {
    g.strokeStyle = COLORS.goal; g.lineWidth = 2;
    g.beginPath(); g.arc(T.X(d.goal[0]), T.Y(d.goal[1]), d.goal_tol * T.s, 0, 2 * Math.PI);
    g.stroke();
    g.fillStyle = COLORS.goal;
    g.beginPath(); g.arc(T.X(d.goal[0]), T.Y(d.goal[1]), 3, 0, 2 * Math.PI); g.fill();
  }

  // ---------------------------------------------------------------- strip chart
  var STRIP = { left: 118, right: 12, top: 6, rowH: 46, gap: 6 };
  function stripLayout() {
    var d = S.data, W = stripCanvas.clientWidth || 1200;
    var H = STRIP.top + d.rows.length * (STRIP.rowH + STRIP.gap) + 18;
    // the label column as wide as its longest label (a row label is never cut)
    var g = stripCanvas.getContext('2d'), left = STRIP.left;
    g.font = '12px system-ui,sans-serif';
    d.rows.forEach(function (row) { left = Math.max(left, Math.ceil(g.measureText(row.label).width) + 12); });
    left = Math.min(left, Math.floor(W / 3));
    return { W: W, H: H, x0: left, x1: W - STRIP.right, tmax: Math.max((d.nStates - 1) * d.dt, d.dt) };
  }
  function renderStripBase() {
    var d = S.data, L = stripLayout(), dpr = window.devicePixelRatio || 1;
    var c = document.createElement('canvas');
    c.width = Math.round(L.W * dpr); c.height = Math.round(L.H * dpr);
    var g = c.getContext('2d');
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    g.fillStyle = '#fff'; g.fillRect(0, 0, L.W, L.H);
    g.font = '12px system-ui,sans-serif'; g.textBaseline = 'middle';
    var tx = function (t) { return L.x0 + (L.x1 - L.x0) * t / L.tmax; };
    d.rows.forEach(function (row, ri) {
      var y0 = STRIP.top + ri * (STRIP.rowH + STRIP.gap), y1 = y0 + STRIP.rowH;
      var lo = Infinity, hi = -Infinity;
      d.planners.forEach(function (p) {
        var a = seriesOf(p, row.key);
        if (!a) return;
        for (var j = 0; j < p.n; j++) if (isFinite(a[j])) { lo = Math.min(lo, a[j]); hi = Math.max(hi, a[j]); }
      });
      if (!isFinite(lo)) { lo = 0; hi = 1; }
      if (hi - lo < 1e-9) { lo -= 0.5; hi += 0.5; }
      var padv = (hi - lo) * 0.08; lo -= padv; hi += padv;
      row.lo = lo; row.hi = hi; row.y0 = y0; row.y1 = y1;
      var ty = function (v) { return y1 - (y1 - y0) * (v - lo) / (hi - lo); };
      g.fillStyle = '#fafafa'; g.fillRect(L.x0, y0, L.x1 - L.x0, STRIP.rowH);
      g.strokeStyle = '#ddd'; g.lineWidth = 1; g.strokeRect(L.x0 + 0.5, y0 + 0.5, L.x1 - L.x0, STRIP.rowH);
      if (lo < 0 && hi > 0) {
        g.beginPath(); g.moveTo(L.x0, ty(0)); g.lineTo(L.x1, ty(0)); g.stroke();
      }
      g.fillStyle = '#333'; g.textAlign = 'right';
      g.fillText(row.label, L.x0 - 6, (y0 + y1) / 2);
      g.fillStyle = '#888'; g.font = '10px system-ui,sans-serif';
      g.fillText(fmt(hi - padv), L.x0 - 6, y0 + 6); g.fillText(fmt(lo + padv), L.x0 - 6, y1 - 6);
      g.font = '12px system-ui,sans-serif';
      d.planners.forEach(function (p) {
        var a = seriesOf(p, row.key);
        if (!a) return;
        g.strokeStyle = p.color; g.lineWidth = 1.3; g.beginPath();
        var pen = false;
        for (var j = 0; j < p.n; j++) {
          if (!isFinite(a[j])) { pen = false; continue; }
          var X = tx(j * d.dt), Y = ty(a[j]);
          if (pen) g.lineTo(X, Y); else { g.moveTo(X, Y); pen = true; }
        }
        g.stroke();
      });
    });
    g.fillStyle = '#555'; g.textAlign = 'center'; g.textBaseline = 'bottom';
    var step = niceStep(L.tmax / 10);
    for (var t = 0; t <= L.tmax + 1e-9; t += step) g.fillText(t.toFixed(step < 1 ? 1 : 0) + ' s', tx(t), L.H - 1);
    d.strip = { canvas: c, L: L };
  }
  function fmt(v) { return Math.abs(v) >= 100 ? v.toFixed(0) : Math.abs(v) >= 1 ? v.toFixed(2) : v.toFixed(3); }
  function niceStep(x) {
    var e = Math.pow(10, Math.floor(Math.log10(Math.max(x, 1e-6)))), f = x / e;
    return (f <= 1 ? 1 : f <= 2 ? 2 : f <= 5 ? 5 : 10) * e;
  }
  function drawStrip() {
    var d = S.data;
    if (!d) return;
    var W = stripCanvas.clientWidth || 1200;
    if (!d.strip || Math.abs(d.strip.L.W - W) > 1) renderStripBase();
    var L = d.strip.L, dpr = window.devicePixelRatio || 1;
    if (stripCanvas.width !== d.strip.canvas.width || stripCanvas.height !== d.strip.canvas.height) {
      stripCanvas.width = d.strip.canvas.width; stripCanvas.height = d.strip.canvas.height;
      stripCanvas.style.height = L.H + 'px';
    }
    var g = stripCanvas.getContext('2d');
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.drawImage(d.strip.canvas, 0, 0);
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    var X = L.x0 + (L.x1 - L.x0) * (S.i * d.dt) / L.tmax;
    g.strokeStyle = '#000'; g.lineWidth = 1.2;
    g.beginPath(); g.moveTo(X, 0); g.lineTo(X, L.H - 14); g.stroke();
    d.rows.forEach(function (row) {
      d.planners.forEach(function (p) {
        var a = seriesOf(p, row.key);
        if (!a) return;
        var v = a[at(p, S.i)];
        if (!isFinite(v)) return;
        var Y = row.y1 - (row.y1 - row.y0) * (v - row.lo) / (row.hi - row.lo);
        g.fillStyle = p.color; g.beginPath(); g.arc(X, Y, 3, 0, 2 * Math.PI); g.fill();
      });
    });
  }
  function drawReadout() {
    var d = S.data, rows = ['<tr><th>t = ' + (S.i * d.dt).toFixed(1) + ' s</th>'];
    d.planners.forEach(function (p) {
      rows.push('<th style="color:' + p.color + '">' + esc(p.name) + '</th>');
    });
    rows.push('</tr>');
    d.rows.forEach(function (row) {
      rows.push('<tr><th>' + esc(row.label) + '</th>');
      d.planners.forEach(function (p) {
        var a = seriesOf(p, row.key), v = a ? a[at(p, S.i)] : NaN;
        rows.push('<td>' + (isFinite(v) ? fmt(v) : '–') + '</td>');
      });
      rows.push('</tr>');
    });
    $('readout').innerHTML = rows.join('');
  }
  function esc(s) {
    return String(s).replace(/[&<>"]/g, function (c) {
      return { '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;' }[c];
    });
  }

  // ---------------------------------------------------------------- controls
  function draw() {
    if (!S.data) return;
    drawMap(); drawStrip(); drawReadout();
    $('time').textContent = 't = ' + (S.i * S.data.dt).toFixed(1) + ' s';
  }
  function setIndex(i) {
    if (!S.data) return;
    S.i = Math.max(0, Math.min(S.data.nStates - 1, Math.round(i)));
    slider.value = String(S.i);
    draw();
  }
  async function showSeed(seed) {
    $('status').textContent = 'loading seed ' + seed + '…';
    var d = await loadSeed(seed);
    var keepT = S.data ? S.i * S.data.dt : 0;
    S.data = d; S.seed = seed;
    slider.max = String(d.nStates - 1);
    var focus = $('focus'), old = focus.value;
    focus.innerHTML = d.planners.map(function (p, k) {
      return '<option value="' + k + '">' + esc(p.name) + '</option>';
    }).join('');
    if (old && +old < d.planners.length) focus.value = old;
    S.focus = +focus.value || 0;
    var meta = MANIFEST.seeds.filter(function (m) { return m.seed === seed; })[0] || {};
    var note = d.planners.length + ' planner(s) on seed ' + seed + '; ';
    note += meta.rollouts ? 'evaluated rollouts embedded.' :
      meta.rollouts_recorded ? 'rollouts were recorded but left out of this file (size cap).' :
      'rollouts not recorded (run fuzzydwa compare --record-rollouts to see them).';
    if (meta.scan_recorded && !meta.scan) note += ' Lidar returns left out of this file (size cap).';
    if (MANIFEST.omitted && MANIFEST.omitted.length) {
      note += ' Seeds left out (size cap): ' + MANIFEST.omitted.join(', ') + '.';
    }
    $('status').textContent = note;
    setIndex(keepT / d.dt);
  }
  function togglePlay(on) {
    S.playing = on === undefined ? !S.playing : on;
    $('play').textContent = S.playing ? 'pause' : 'play';
    if (S.playing) {
      if (S.data && S.i >= S.data.nStates - 1) setIndex(0);
      S.last = performance.now();
      acc = 0;
      clearTimeout(S.timer);
      S.timer = setTimeout(tick, FRAME_MS);
    }
  }
  // Playback on timers (not requestAnimationFrame, which headless and hidden pages throttle):
  // the slider advances by the time elapsed times the speed.
  var acc = 0, FRAME_MS = 33;
  function tick() {
    if (!S.playing || !S.data) return;
    var now = performance.now();
    acc += (now - S.last) / 1000 * S.speed / S.data.dt;
    S.last = now;
    if (acc >= 1) {
      var n = Math.floor(acc); acc -= n;
      setIndex(S.i + n);
      if (S.i >= S.data.nStates - 1) { togglePlay(false); return; }
    }
    S.timer = setTimeout(tick, FRAME_MS);
  }
  function syncFocus() {  // the focus planner matters only when overlaid
    $('focuswrap').style.opacity = S.layout === 'side' ? 0.5 : 1;
  }
  function wire() {
    var sel = $('seed');
    sel.innerHTML = MANIFEST.seeds.map(function (m) {
      var o = Object.keys(m.outcomes).map(function (k) {
        return k + ': ' + m.outcomes[k].replace(/_/g, ' ');
      }).join(', ');
      return '<option value="' + m.seed + '">' + m.seed + ' (' + esc(o) + ')' +
        (m.rollouts ? ' · rollouts' : '') + '</option>';
    }).join('');
    sel.addEventListener('change', function () { showSeed(+sel.value).catch(report); });
    slider.addEventListener('input', function () { setIndex(+slider.value); });
    $('play').addEventListener('click', function () { togglePlay(); });
    $('speed').addEventListener('change', function () { S.speed = +$('speed').value; });
    $('layout').addEventListener('change', function () {
      S.layout = $('layout').value;
      syncFocus();
      draw();
    });
    syncFocus();
    $('focus').addEventListener('change', function () { S.focus = +$('focus').value; draw(); });
    ['show-rollouts', 'show-sensor', 'show-path', 'show-trail', 'show-perception'].forEach(function (id) {
      if ($(id)) $(id).addEventListener('change', draw);  // perception: only with realism
    });
    $('follow').addEventListener('change', function () {
      if ($('follow').checked && S.view.zoom < 2) S.view.zoom = 4;
      if (!$('follow').checked) S.view = { zoom: 1, cx: null, cy: null };
      draw();
    });
    document.addEventListener('keydown', function (e) {
      if (e.target && (e.target.tagName === 'SELECT' || e.target.tagName === 'INPUT' && e.target.type !== 'range')) return;
      if (e.key === 'ArrowRight') { setIndex(S.i + (e.shiftKey ? 10 : 1)); e.preventDefault(); }
      else if (e.key === 'ArrowLeft') { setIndex(S.i - (e.shiftKey ? 10 : 1)); e.preventDefault(); }
      else if (e.key === ' ') { togglePlay(); e.preventDefault(); }
    });
    // Zoom (wheel, about the pointer) and pan (drag), shared by every panel.
    function panelAt(sx) {
      var W = mapCanvas.clientWidth, ps = panels(W, mapCanvas.clientHeight);
      for (var k = 0; k < ps.length; k++) if (sx >= ps[k].x && sx < ps[k].x + ps[k].w) return ps[k];
      return ps[0];
    }
    function centre() {
      var m = S.data.map;
      if (S.view.cx === null) { S.view.cx = m.ox + m.w * m.res / 2; S.view.cy = m.oy + m.h * m.res / 2; }
    }
    mapCanvas.addEventListener('wheel', function (e) {
      if (!S.data) return;
      e.preventDefault();
      centre();
      var r = mapCanvas.getBoundingClientRect(), sx = e.clientX - r.left, sy = e.clientY - r.top;
      var pn = panelAt(sx), before = transform(pn).inv(sx, sy);
      S.view.zoom = Math.max(0.5, Math.min(40, S.view.zoom * Math.exp(-e.deltaY * 0.0015)));
      var after = transform(pn).inv(sx, sy);
      if (!$('follow').checked) { S.view.cx += before[0] - after[0]; S.view.cy += before[1] - after[1]; }
      drawMap();
    }, { passive: false });
    var drag = null;
    mapCanvas.addEventListener('pointerdown', function (e) {
      if (!S.data || $('follow').checked) return;
      centre();
      drag = { x: e.clientX, y: e.clientY, cx: S.view.cx, cy: S.view.cy };
      mapCanvas.setPointerCapture(e.pointerId);
    });
    mapCanvas.addEventListener('pointermove', function (e) {
      if (!drag) return;
      var s = transform(panelAt(0)).s;
      S.view.cx = drag.cx - (e.clientX - drag.x) / s; S.view.cy = drag.cy + (e.clientY - drag.y) / s;
      drawMap();
    });
    mapCanvas.addEventListener('pointerup', function () { drag = null; });
    mapCanvas.addEventListener('dblclick', function () {
      S.view = { zoom: 1, cx: null, cy: null }; $('follow').checked = false; drawMap();
    });
    var scrub = false;
    function stripSeek(e) {
      if (!S.data || !S.data.strip) return;
      var L = S.data.strip.L, r = stripCanvas.getBoundingClientRect();
      var t = (e.clientX - r.left - L.x0) / (L.x1 - L.x0) * L.tmax;
      setIndex(t / S.data.dt);
    }
    stripCanvas.addEventListener('pointerdown', function (e) {
      scrub = true; stripCanvas.setPointerCapture(e.pointerId); stripSeek(e);
    });
    stripCanvas.addEventListener('pointermove', function (e) { if (scrub) stripSeek(e); });
    stripCanvas.addEventListener('pointerup', function () { scrub = false; });
    window.addEventListener('resize', function () { if (S.data) { S.data.strip = null; draw(); } });
  }

  // ---------------------------------------------------------------- self-test (#selftest)
  function hashCanvas(c) {
    var px = c.getContext('2d').getImageData(0, 0, c.width, c.height).data, h = 2166136261;
    for (var i = 0; i < px.length; i += 4) {
      h ^= px[i] | (px[i + 1] << 8) | (px[i + 2] << 16);
      h = Math.imul(h, 16777619) >>> 0;
    }
    return h.toString(16);
  }
  function snap() {
    return { map: hashCanvas(mapCanvas), strip: hashCanvas(stripCanvas), i: S.i,
             counters: Object.assign({}, S.counters), routes: Object.assign({}, S.routes) };
  }
  function wait(ms) { return new Promise(function (r) { setTimeout(r, ms); }); }
  async function selftest(loadMs) {
    var r = { load_ms: loadMs, seeds: MANIFEST.seeds.length, planners: S.data.planners.length,
              states: S.data.nStates };
    r.start = snap();
    setIndex(0);
    r.at0 = snap();
    slider.value = String(Math.floor(S.data.nStates / 2));
    slider.dispatchEvent(new Event('input', { bubbles: true }));
    r.moved = snap();
    r.slider_changes_map = r.at0.map !== r.moved.map;
    r.slider_changes_strip = r.at0.strip !== r.moved.strip;
    $('layout').value = 'overlay'; $('layout').dispatchEvent(new Event('change'));
    r.overlay = snap();
    r.layout_changes_map = r.overlay.map !== r.moved.map;
    $('layout').value = 'side'; $('layout').dispatchEvent(new Event('change'));
    var pc = $('show-perception');
    if (pc) {  // runs with realism: the cycle with the most tracks, with and without them
      var most = -1, busiest = 0;
      S.data.planners.forEach(function (p) {
        var P = p.perception;
        for (var c = 0; P && c + 1 < P.t_off.length; c++) {
          if (P.t_off[c + 1] - P.t_off[c] > most) { most = P.t_off[c + 1] - P.t_off[c]; busiest = c; }
        }
      });
      setIndex(busiest);
      var shown = snap();
      r.perception_at = shown;
      pc.checked = false; pc.dispatchEvent(new Event('change'));
      r.perception_hidden = snap();
      r.perception_toggle_changes_map = r.perception_hidden.map !== shown.map;
      pc.checked = true; pc.dispatchEvent(new Event('change'));
    }
    setIndex(0);
    $('play').click();
    await wait(600);
    togglePlay(false);
    r.play_advanced = S.i > 0;
    r.played_to = S.i;
    if (MANIFEST.seeds.length > 1) {
      var other = MANIFEST.seeds[1].seed, sel = $('seed');
      var before = snap();
      sel.value = String(other);
      await showSeed(other);
      r.other_seed = snap();
      r.seed_changes_map = r.other_seed.map !== before.map;
      r.seed_shown = S.seed;
    }
    r.errors = ERRORS.slice();
    r.ok = !r.errors.length && r.slider_changes_map && r.slider_changes_strip;
    return r;
  }

  // ---------------------------------------------------------------- start
  function hashOptions() {
    var out = {};
    location.hash.replace(/^#/, '').split('&').forEach(function (kv) {
      if (!kv) return;
      var k = kv.split('=');
      out[decodeURIComponent(k[0])] = k.length > 1 ? decodeURIComponent(k.slice(1).join('=')) : '';
    });
    return out;
  }
  async function main() {
    var t0 = performance.now();
    wire();
    if (!MANIFEST.seeds.length) { $('status').textContent = 'no episode to show'; return; }
    var opt = hashOptions();
    var first = MANIFEST.first_seed !== null ? MANIFEST.first_seed : MANIFEST.seeds[0].seed;
    if ('seed' in opt && MANIFEST.seeds.some(function (m) { return m.seed === +opt.seed; })) first = +opt.seed;
    $('seed').value = String(first);
    if (opt.layout === 'overlay' || opt.layout === 'side') {
      $('layout').value = opt.layout; S.layout = opt.layout; syncFocus();
    }
    if ('follow' in opt) { $('follow').checked = true; S.view.zoom = 4; }
    if (opt.hide) {  // e.g. #hide=trail,sensor: those layers start unchecked
      opt.hide.split(',').forEach(function (name) {
        var box = $('show-' + name.trim());
        if (box) box.checked = false;
      });
    }
    if ('zoom' in opt && isFinite(+opt.zoom)) S.view.zoom = Math.max(0.5, Math.min(40, +opt.zoom));
    await showSeed(first);
    if ('focus' in opt) { $('focus').value = opt.focus; S.focus = +$('focus').value || 0; }
    if ('t' in opt && isFinite(+opt.t)) setIndex(+opt.t / S.data.dt);
    var loadMs = performance.now() - t0;
    document.documentElement.dataset.ready = '1';
    document.documentElement.dataset.loadMs = loadMs.toFixed(1);
    if ('selftest' in opt) {
      var out = $('selftest');
      try {
        var r = await selftest(loadMs);
        out.textContent = JSON.stringify(r);
      } catch (e) {
        report(e && e.stack ? e.stack : e);
        out.textContent = JSON.stringify({ ok: false, errors: ERRORS.slice() });
      }
      out.hidden = false;
    }
  }
  main().catch(function (e) {
    report(e && e.stack ? e.stack : e);
    if (/selftest/.test(location.hash)) {
      var out = $('selftest');
      out.textContent = JSON.stringify({ ok: false, errors: ERRORS.slice() });
      out.hidden = false;
    }
  });
})();
