#include <compctl/studies/snake_html.hpp>

#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <stdexcept>

namespace compctl {
namespace {

double rounded(double x) { return std::isfinite(x) ? std::round(x * 1e5) / 1e5 : 0.0; }

nlohmann::json pair(Vec2 p) { return nlohmann::json::array({rounded(p.x), rounded(p.y)}); }

// The page. Plain JavaScript, no libraries; DATA is replaced by the JSON (with "</" escaped).
const char* const kPage = R"PAGE(<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>compctl snake replay</title>
<style>
body { font-family: sans-serif; font-size: 13px; margin: 6px; background: #ffffff; color: #222222; }
#bar { margin-bottom: 4px; }
#bar > * { vertical-align: middle; margin-right: 6px; }
canvas { border: 1px solid #bbbbbb; display: block; }
</style></head>
<body>
<div id="bar"><select id="run"></select><button id="play">pause</button>speed
<select id="speed"><option>0.25</option><option>0.5</option><option selected>1</option><option>2</option><option>4</option></select>
<input type="range" id="slider" min="0" max="1000" step="1" value="0" style="width:260px"><span id="clock"></span></div>
<canvas id="view" width="780" height="520"></canvas>
<script type="application/json" id="episode-data">DATA</script>
<script>
(function () {
  'use strict';
  var data = JSON.parse(document.getElementById('episode-data').textContent);
  if (data.title) document.title = 'compctl snake: ' + data.title;
  var canvas = document.getElementById('view'), ctx = canvas.getContext('2d');
  var runSelect = document.getElementById('run'), playButton = document.getElementById('play');
  var speedSelect = document.getElementById('speed'), slider = document.getElementById('slider');
  var clock = document.getElementById('clock');
  var SNAKE = '#d62728', HEAD = '#1f77b4', COM = '#7f7f7f', GOAL = '#2ca02c', SWITCH = '#ff7f0e';
  var run = null, view = null, t = 0, playing = true, last = null;

  var params = {};
  location.hash.replace(/^#/, '').split('&').forEach(function (kv) {
    if (!kv) return;
    var i = kv.indexOf('=');
    params[i < 0 ? kv : kv.slice(0, i)] = i < 0 ? '' : decodeURIComponent(kv.slice(i + 1));
  });

  data.runs.forEach(function (r, i) {
    var o = document.createElement('option');
    o.value = i; o.textContent = r.name; runSelect.appendChild(o);
  });
  if (data.runs.length < 2) runSelect.style.display = 'none';

  function duration() { return run.frames[run.frames.length - 1].t; }
  function frameAt(time) {
    var i = Math.floor(time / run.dt + 1e-9);
    return Math.max(0, Math.min(run.frames.length - 1, i));
  }

  // The view: every segment centre, trail point and the goal fit, equal scale, y up.
  function fit() {
    var x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
    function grow(x, y) { x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y); }
    run.frames.forEach(function (f) { f.segments.forEach(function (s) { grow(s[0], s[1]); }); });
    if (run.goal) { grow(run.goal.x - run.goal.radius, run.goal.y - run.goal.radius);
                    grow(run.goal.x + run.goal.radius, run.goal.y + run.goal.radius); }
    var m = data.segment_length;
    x0 -= m; x1 += m; y0 -= m; y1 += m;
    var top = 70;  // room for the text
    var s = Math.min(canvas.width / (x1 - x0), (canvas.height - top) / (y1 - y0));
    view = { s: s, ox: (canvas.width - s * (x1 - x0)) / 2 - s * x0,
             oy: top + (canvas.height - top - s * (y1 - y0)) / 2 + s * y1 };
  }
  function px(p) { return [view.ox + view.s * p[0], view.oy - view.s * p[1]]; }

  function trail(n, key, colour, dash) {
    ctx.strokeStyle = colour; ctx.lineWidth = 2; ctx.setLineDash(dash); ctx.beginPath();
    for (var i = 0; i <= n; ++i) { var q = px(run.frames[i][key]); if (i) ctx.lineTo(q[0], q[1]); else ctx.moveTo(q[0], q[1]); }
    ctx.stroke(); ctx.setLineDash([]);
  }

  function grid() {
    ctx.strokeStyle = '#eeeeee'; ctx.lineWidth = 1;
    var step = view.s > 60 ? 0.5 : (view.s > 20 ? 1 : 5);
    var xa = -view.ox / view.s, xb = (canvas.width - view.ox) / view.s;
    var ya = (view.oy - canvas.height) / view.s, yb = view.oy / view.s;
    for (var x = Math.ceil(xa / step) * step; x <= xb; x += step) {
      var a = px([x, 0])[0]; ctx.beginPath(); ctx.moveTo(a, 0); ctx.lineTo(a, canvas.height); ctx.stroke(); }
    for (var y = Math.ceil(ya / step) * step; y <= yb; y += step) {
      var b = px([0, y])[1]; ctx.beginPath(); ctx.moveTo(0, b); ctx.lineTo(canvas.width, b); ctx.stroke(); }
  }

  function draw() {
    var n = frameAt(t), f = run.frames[n];
    ctx.fillStyle = '#ffffff'; ctx.fillRect(0, 0, canvas.width, canvas.height);
    grid();
    if (run.goal) {
      var g = px([run.goal.x, run.goal.y]);
      ctx.strokeStyle = GOAL; ctx.lineWidth = 2; ctx.beginPath();
      ctx.arc(g[0], g[1], Math.max(3, run.goal.radius * view.s), 0, 2 * Math.PI); ctx.stroke();
      ctx.beginPath(); ctx.moveTo(g[0] - 5, g[1]); ctx.lineTo(g[0] + 5, g[1]); ctx.moveTo(g[0], g[1] - 5);
      ctx.lineTo(g[0], g[1] + 5); ctx.stroke();
    }
    trail(n, 'com', COM, [4, 3]);
    trail(n, 'head', HEAD, []);
    run.switches.forEach(function (s) {
      if (s.step > n) return;
      var q = px(run.frames[Math.max(0, s.step - 1)].head);
      ctx.fillStyle = SWITCH; ctx.beginPath(); ctx.arc(q[0], q[1], 4, 0, 2 * Math.PI); ctx.fill();
    });
    // The segments, pure SNAKE colour, at least a few pixels wide so they stay visible when zoomed out.
    var len = Math.max(6, data.segment_length * view.s), wid = Math.max(4, data.segment_width * view.s);
    ctx.fillStyle = SNAKE;
    f.segments.forEach(function (s) {
      var q = px(s);
      ctx.save(); ctx.translate(q[0], q[1]); ctx.rotate(-s[2]);
      ctx.fillRect(-len / 2, -wid / 2, len, wid); ctx.restore();
    });
    var h = px(f.segments[0]);
    ctx.fillStyle = '#000000'; ctx.beginPath(); ctx.arc(h[0], h[1], 2, 0, 2 * Math.PI); ctx.fill();

    ctx.fillStyle = '#222222'; ctx.font = '14px sans-serif';
    var line = 't = ' + f.t.toFixed(2) + ' s   style: ' + f.style + (f.blend < 1 ? ' (blending, ' + f.blend.toFixed(2) + ')' : '');
    if (run.goal) line += '   goal (' + run.goal.x + ', ' + run.goal.y + ')' + (run.arrived ? ', arrived' : ', not reached');
    ctx.fillText(line, 8, 18);
    ctx.font = '12px sans-serif';
    f.weights.forEach(function (w, i) {
      var y = 28 + 13 * i;
      ctx.fillStyle = '#222222'; ctx.fillText(run.rows[i] || ('row ' + i), 8, y + 10);
      ctx.fillStyle = '#dddddd'; ctx.fillRect(70, y + 1, 150, 10);
      ctx.fillStyle = HEAD; ctx.fillRect(70, y + 1, 150 * w, 10);
      ctx.fillStyle = '#222222'; ctx.fillText(w.toFixed(3), 226, y + 10);
    });
    clock.textContent = f.t.toFixed(2) + ' / ' + duration().toFixed(2) + ' s';
    slider.value = Math.round(1000 * t / Math.max(duration(), 1e-9));
  }

  function select(i) {
    run = data.runs[Math.max(0, Math.min(data.runs.length - 1, i))];
    runSelect.value = data.runs.indexOf(run);
    fit(); t = Math.min(t, duration()); draw();
  }

  function tick(now) {
    if (playing) {
      if (last !== null) t += (now - last) / 1000 * parseFloat(speedSelect.value);
      if (t >= duration()) { t = duration(); playing = false; playButton.textContent = 'play'; }
      draw();
    }
    last = now;
    requestAnimationFrame(tick);
  }

  runSelect.addEventListener('change', function () { t = 0; select(parseInt(runSelect.value, 10)); });
  playButton.addEventListener('click', function () {
    if (!playing && t >= duration()) t = 0;
    playing = !playing; playButton.textContent = playing ? 'pause' : 'play'; last = null;
  });
  slider.addEventListener('input', function () { t = duration() * slider.value / 1000; draw(); });

  t = parseFloat(params.t || '0') || 0;
  if ('pause' in params) { playing = false; playButton.textContent = 'play'; }
  select(parseInt(params.run || '0', 10) || 0);
  requestAnimationFrame(tick);
})();
</script>
</body></html>
)PAGE";

}  // namespace

nlohmann::json snake_replay_json(const std::string& title, const std::vector<SnakeReplayRun>& runs,
                                 const CompositionalController& controller, const SnakeDefinition& snake) {
  nlohmann::json rows = nlohmann::json::array();
  for (std::size_t k = 0; k < controller.task_count(); ++k) rows.push_back(controller.task_name(k));
  nlohmann::json runs_json = nlohmann::json::array();
  for (const SnakeReplayRun& r : runs) {
    nlohmann::json frames = nlohmann::json::array();
    for (const SnakeSteeringRecord& f : r.run.records) {
      nlohmann::json segments = nlohmann::json::array();
      for (const SegmentPose& p : f.segments)
        segments.push_back({rounded(p.position.x), rounded(p.position.y), rounded(p.angle)});
      nlohmann::json weights = nlohmann::json::array();
      for (Eigen::Index i = 0; i < f.weights.size(); ++i) weights.push_back(rounded(f.weights[i]));
      frames.push_back({{"t", rounded(f.time)},
                        {"head", pair(f.head)},
                        {"com", pair(f.centre_of_mass)},
                        {"heading", rounded(f.heading)},
                        {"style", to_string(f.style)},
                        {"blend", rounded(f.blend)},
                        {"weights", weights},
                        {"segments", segments}});
    }
    nlohmann::json switches = nlohmann::json::array();
    for (const SnakeSwitch& s : r.run.switches)
      switches.push_back({{"t", rounded(s.time)}, {"step", s.step}, {"to", to_string(s.to)}});
    nlohmann::json goal = nullptr;
    if (r.run.goal)
      goal = {{"x", rounded(r.run.goal->position.x)},
              {"y", rounded(r.run.goal->position.y)},
              {"radius", rounded(r.run.goal->radius)}};
    runs_json.push_back({{"name", r.name},
                         {"dt", r.run.control_step},
                         {"steps", r.run.steps},
                         {"rows", rows},
                         {"goal", goal},
                         {"arrived", r.run.arrived},
                         {"switches", switches},
                         {"frames", frames}});
  }
  return {{"title", title},
          {"segment_length", snake.segment_length},
          {"segment_width", snake.segment_width},
          {"runs", runs_json}};
}

std::string snake_replay_html(const nlohmann::json& data) {
  // "</" inside the block would end the script element; "<\/" is the same JSON string.
  std::string json = data.dump();
  std::string escaped;
  escaped.reserve(json.size());
  for (std::size_t i = 0; i < json.size(); ++i) {
    escaped += json[i];
    if (json[i] == '<' && i + 1 < json.size() && json[i + 1] == '/') escaped += '\\';
  }
  std::string page = kPage;
  const std::size_t at = page.find("DATA</script>");
  page.replace(at, 4, escaped);
  return page;
}

void write_snake_html(const std::string& path, const std::string& flag, const std::string& title,
                      const std::vector<SnakeReplayRun>& runs, const CompositionalController& controller,
                      const SnakeDefinition& snake) {
  try {
    write_file_atomically(path, snake_replay_html(snake_replay_json(title, runs, controller, snake)));
  } catch (const std::runtime_error& e) {
    throw ConfigError(flag, "'" + path + "'", std::string("cannot write the page: ") + e.what());
  }
}

}  // namespace compctl
