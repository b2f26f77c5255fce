// morphwalk live: connection to the server, keyboard / gamepad / button input, HUD.
import { SpeedChart, TopView } from "./view.js";

const SPEED_STEP = 0.05;        // [m/s] per key press
const CURVATURE_STEP = 0.5;     // [1/m] per key press
const LATERAL_STEP = 0.025;     // [m/s] side-step speed per key press (Q / E)
const YAW_STEP = 0.15;          // [rad/s] turn-on-the-spot rate per key press (Z / C)
const UI_MAX_CURVATURE = 4.0;   // [1/m] keyboard / stick range (the server clamps to its own limits)
const PUSH_ARM_MS = 2500;
const GAMEPAD_DEADZONE = 0.15;
const GAMEPAD_SEND_MS = 50;

const $ = (id) => document.getElementById(id);

const app = {
  ws: null,
  hello: null,
  state: null,
  youControl: false,
  connected: false,
  target: { speed: 0, curvature: 0, yaw_rate: 0, lateral_speed: 0 },
  pushArmedUntil: 0,
  retryMs: 500,
  stats: { fps: 0, frames: 0, states: 0, sent: 0, errors: 0, warnings: 0, lastError: null, lastWarning: null },
  gamepad: { active: false, lastSend: 0, buttons: [] },
};
window.morphwalk = app;         // for tests and the curious: window.morphwalk.state, .stats, .send()

const view = new TopView($("view"));
const chart = new SpeedChart($("chart"));

// -- connection ----------------------------------------------------------------------------------
// The server may require the token of the page's URL (any address other than 127.0.0.1): pass it on.
const TOKEN = new URLSearchParams(location.search).get("token");

function connect() {
  const proto = location.protocol === "https:" ? "wss" : "ws";
  const query = TOKEN ? `?token=${encodeURIComponent(TOKEN)}` : "";
  const ws = new WebSocket(`${proto}://${location.host}/ws${query}`);
  app.ws = ws;
  ws.onopen = () => {
    app.connected = true;
    app.retryMs = 500;
    setConnection(true);
  };
  ws.onmessage = (ev) => {
    let msg;
    try { msg = JSON.parse(ev.data); } catch { return; }
    receive(msg);
  };
  ws.onclose = () => {
    app.connected = false;
    app.youControl = false;
    setConnection(false);
    setTimeout(connect, app.retryMs);
    app.retryMs = Math.min(5000, app.retryMs * 2);
  };
}

function send(message) {
  if (!app.ws || app.ws.readyState !== WebSocket.OPEN) return false;
  app.ws.send(JSON.stringify(message));
  app.stats.sent++;
  return true;
}
app.send = send;

function receive(msg) {
  switch (msg.type) {
    case "hello":
      app.hello = msg;
      app.youControl = msg.you_control;
      $("scenario").textContent = `scenario ${msg.scenario}${msg.recording ? " · ● recording" : ""}`;
      updateRole();
      break;
    case "state":
      if (app.state && msg.time_s < app.state.time_s) view.reset();
      app.state = msg;
      app.stats.states++;
      if (msg.you_control !== app.youControl) { app.youControl = msg.you_control; updateRole(); }
      chart.add(msg);
      break;
    case "control": {
      const gained = msg.you_control && !app.youControl;
      app.youControl = msg.you_control;
      if (gained && app.state) {
        const c = app.state.commanded;
        app.target = { speed: c.speed, curvature: c.curvature, yaw_rate: c.yaw_rate ?? 0,
                       lateral_speed: c.lateral_speed ?? 0 };
      }
      updateRole();
      $("viewers").textContent = msg.viewers;
      break;
    }
    case "notice":
      if (msg.kind === "push") view.addPush(app.state, msg);
      if (msg.kind === "reset") { view.reset(); app.target = restTarget(); }
      toast(msg.message, false);
      break;
    case "warning":
      // clamped, given-path, jointly-limited (a joint limit of hello.limits.joint_limits lowered
      // msg.requested[field] to msg.fields[field]): all shown the same way
      app.stats.warnings++;
      app.stats.lastWarning = msg;
      toast(msg.message, false);
      break;
    case "error":
      app.stats.errors++;
      app.stats.lastError = msg;
      toast(msg.message, true);
      break;
    default:
      break;
  }
}

function setConnection(on) {
  const el = $("connection");
  el.textContent = on ? "connected" : "disconnected – retrying";
  el.className = `pill ${on ? "pill-on" : "pill-off"}`;
}

function updateRole() {
  const el = $("role");
  el.textContent = app.youControl ? "you control" : "viewer";
  el.className = `pill ${app.youControl ? "pill-control" : ""}`;
  $("btn-control").disabled = app.youControl;
}

// -- commands ------------------------------------------------------------------------------------
function limits() {
  const l = app.hello ? app.hello.limits
    : { max_speed_m_s: 0.35, max_curvature_1_m: 9.0, max_yaw_rate_rad_s: 0.6, max_lateral_speed_m_s: 0.1 };
  return { vmax: l.max_speed_m_s, vmin: -Math.min(0.15, l.max_speed_m_s),
           kmax: Math.min(UI_MAX_CURVATURE, l.max_curvature_1_m),
           ymax: l.max_yaw_rate_rad_s, wmax: l.max_lateral_speed_m_s };
}

const restTarget = () => ({ speed: 0, curvature: 0, yaw_rate: 0, lateral_speed: 0 });

const clamp = (v, lo, hi) => Math.min(hi, Math.max(lo, v));
const round = (v, digits = 6) => Number(v.toFixed(digits)) + 0;   // 0.1 stays 0.1 (no 0.09999…), -0 -> 0

function sendTarget() {
  if (!app.youControl) {
    toast("You are a viewer: press T (or “Take control”) to steer.", false);
    return;
  }
  const t = app.target;
  send({ type: "command", speed: round(t.speed), curvature: round(t.curvature), yaw_rate: round(t.yaw_rate),
         lateral_speed: round(t.lateral_speed) });
}

function act(action) {
  const L = limits();
  const t = app.target;
  switch (action) {
    case "faster": t.speed = clamp(round(t.speed + SPEED_STEP, 3), L.vmin, L.vmax); sendTarget(); break;
    case "slower": t.speed = clamp(round(t.speed - SPEED_STEP, 3), L.vmin, L.vmax); sendTarget(); break;
    case "left": t.curvature = clamp(round(t.curvature + CURVATURE_STEP, 3), -L.kmax, L.kmax); sendTarget(); break;
    case "right": t.curvature = clamp(round(t.curvature - CURVATURE_STEP, 3), -L.kmax, L.kmax); sendTarget(); break;
    // side-steps (+ to the left) and turning on the spot (+ counter-clockwise); the server's command
    // filter lowers them jointly with speed and turn (hello.limits.joint_limits) and says so
    case "step-left": t.lateral_speed = clamp(round(t.lateral_speed + LATERAL_STEP, 4), -L.wmax, L.wmax); sendTarget(); break;
    case "step-right": t.lateral_speed = clamp(round(t.lateral_speed - LATERAL_STEP, 4), -L.wmax, L.wmax); sendTarget(); break;
    case "spin-left": t.yaw_rate = clamp(round(t.yaw_rate + YAW_STEP, 3), -L.ymax, L.ymax); sendTarget(); break;
    case "spin-right": t.yaw_rate = clamp(round(t.yaw_rate - YAW_STEP, 3), -L.ymax, L.ymax); sendTarget(); break;
    case "stop":
      app.target = restTarget();
      if (app.youControl) send({ type: "stop" }); else sendTarget();
      break;
    case "reset":
      if (app.youControl) send({ type: "reset" }); else sendTarget();
      break;
    case "control": send({ type: "take_control" }); break;
    default: break;
  }
}

function push(direction) {
  app.pushArmedUntil = 0;
  document.body.classList.remove("armed");
  if (!app.youControl) { sendTarget(); return; }
  send({ type: "push", direction, delta_v_m_s: app.hello ? app.hello.limits.default_push_delta_v_m_s : 0.2 });
}

const KEY_ACTIONS = {
  ArrowUp: "faster", KeyW: "faster", ArrowDown: "slower", KeyS: "slower",
  ArrowLeft: "left", KeyA: "left", ArrowRight: "right", KeyD: "right",
  KeyQ: "step-left", KeyE: "step-right", KeyZ: "spin-left", KeyC: "spin-right",
  Space: "stop", KeyR: "reset", KeyT: "control",
};
const PUSH_KEYS = {
  ArrowUp: "forward", KeyW: "forward", ArrowDown: "backward", KeyS: "backward",
  ArrowLeft: "left", KeyA: "left", ArrowRight: "right", KeyD: "right",
};

window.addEventListener("keydown", (ev) => {
  if (ev.ctrlKey || ev.metaKey || ev.altKey) return;
  const code = ev.code;
  if (code === "KeyP") {
    app.pushArmedUntil = performance.now() + PUSH_ARM_MS;
    document.body.classList.add("armed");
    toast("Push: press an arrow key for its direction", false);
    ev.preventDefault();
    return;
  }
  if (PUSH_KEYS[code] && performance.now() < app.pushArmedUntil) {
    push(PUSH_KEYS[code]);
    ev.preventDefault();
    return;
  }
  const action = KEY_ACTIONS[code];
  if (!action) return;
  ev.preventDefault();
  if (ev.repeat && (action === "reset" || action === "control" || action === "stop")) return;
  act(action);
});

document.querySelectorAll("button[data-action]").forEach((b) => {
  b.addEventListener("click", () => { act(b.dataset.action); b.blur(); });
});
document.querySelectorAll("button[data-push]").forEach((b) => {
  b.addEventListener("click", () => { push(b.dataset.push); b.blur(); });
});
$("btn-control").addEventListener("click", (ev) => { act("control"); ev.target.blur(); });

// -- gamepad: left stick speed (up/down) and side-step (left/right), right stick curvature; A stop, Y take control
function pollGamepad(now) {
  const pads = navigator.getGamepads ? navigator.getGamepads() : [];
  const pad = Array.from(pads || []).find((p) => p && p.connected);
  if (!pad) return;
  const dz = (v) => (Math.abs(v) < GAMEPAD_DEADZONE ? 0 : (v - Math.sign(v) * GAMEPAD_DEADZONE) / (1 - GAMEPAD_DEADZONE));
  const lx = dz(pad.axes[0] || 0), ly = dz(pad.axes[1] || 0), rx = dz(pad.axes[2] || 0);
  const pressed = pad.buttons.map((b) => b.pressed);
  const edge = (i) => pressed[i] && !app.gamepad.buttons[i];
  if (edge(0)) act("stop");
  if (edge(3)) act("control");
  app.gamepad.buttons = pressed;
  const moving = lx !== 0 || ly !== 0 || rx !== 0;
  if (!moving && !app.gamepad.active) return;
  if (now - app.gamepad.lastSend < GAMEPAD_SEND_MS) return;
  const L = limits();
  app.target.speed = ly <= 0 ? -ly * L.vmax : -ly * -L.vmin;
  app.target.curvature = -rx * L.kmax;
  app.target.lateral_speed = -lx * L.wmax;
  app.gamepad.active = moving;
  app.gamepad.lastSend = now;
  if (app.youControl) sendTarget();
}

// -- HUD -----------------------------------------------------------------------------------------
let toastTimer = null;
function toast(text, isError) {
  if (!text) return;
  const el = $("toast");
  el.textContent = text;
  el.className = `toast${isError ? " toast-error" : ""}`;
  el.hidden = false;
  clearTimeout(toastTimer);
  toastTimer = setTimeout(() => { el.hidden = true; }, 2600);
}

const fmt = (v, d = 2) => (v === null || v === undefined || !Number.isFinite(v) ? "–" : v.toFixed(d));

function updateHud() {
  const s = app.state;
  if (!s) return;
  const state = $("state");
  state.textContent = s.mode;
  state.className = `state state-${s.mode}`;
  $("time").textContent = `t = ${s.time_s.toFixed(1)} s`;
  $("v-cmd").textContent = fmt(s.commanded.speed);
  $("v-app").textContent = fmt(s.applied.speed);
  $("v-ach").textContent = fmt(s.achieved.speed_avg ?? s.achieved.speed);   // signed: < 0 walking backward
  $("k-cmd").textContent = fmt(s.commanded.curvature);
  $("k-app").textContent = fmt(s.applied.curvature);
  $("k-ach").textContent = fmt(s.achieved.curvature);
  $("y-cmd").textContent = fmt(s.commanded.yaw_rate);
  $("y-app").textContent = fmt(s.applied.yaw_rate);
  $("w-cmd").textContent = fmt(s.commanded.lateral_speed, 3);
  $("w-app").textContent = fmt(s.applied.lateral_speed, 3);
  $("steps").textContent = s.steps;
  $("phase").textContent = s.phase;
  $("heading").textContent = `${Math.round((s.heading_rad * 180) / Math.PI)}°`;
  const ratio = s.stats ? s.stats.realtime_ratio : null;
  $("rt").textContent = ratio === null ? "–" : `${ratio.toFixed(2)}×`;
  $("fps").textContent = `${app.stats.fps.toFixed(0)} fps`;
  $("viewers").textContent = s.viewers ?? "–";
  const banner = $("banner");
  if (s.fell) {
    banner.innerHTML = "";
    banner.append("FALLEN");
    const small = document.createElement("small");
    small.textContent = `${s.fall_reason || ""} — press R to reset`;
    banner.append(small);
    banner.hidden = false;
  } else {
    banner.hidden = true;
  }
}

// -- frame loop ----------------------------------------------------------------------------------
let fpsCount = 0;
let fpsStart = performance.now();
let hudAt = 0;
function frame(now) {
  pollGamepad(now);
  view.draw(app.state, app.hello);
  const L = limits();
  chart.draw(L.vmax, L.vmin);
  if (now - hudAt > 66) { updateHud(); hudAt = now; }
  app.stats.frames++;
  fpsCount++;
  if (now - fpsStart >= 1000) {
    app.stats.fps = (fpsCount * 1000) / (now - fpsStart);
    fpsCount = 0;
    fpsStart = now;
  }
  requestAnimationFrame(frame);
}

connect();
requestAnimationFrame(frame);
