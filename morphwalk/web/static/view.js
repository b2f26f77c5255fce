// Top view of the robot on a canvas: floor grid, footprints fading with age, feet, support polygon,
// path ahead, COM (with trail and heading), ZMP, pushes. World frame: x right, y up; metres.

const COLORS = {
  left: [47, 111, 214],
  right: [224, 102, 43],
  support: "rgba(31, 157, 85, 0.16)",
  supportLine: "rgba(31, 157, 85, 0.85)",
  path: "#2f6fd6",
  givenPath: "rgba(110, 120, 135, 0.55)",
  com: "#1d2430",
  trail: "rgba(29, 36, 48, 0.35)",
  zmp: "#d43c3c",
  push: "#c23ad1",
  gridMinor: "rgba(120, 135, 155, 0.16)",
  gridMajor: "rgba(120, 135, 155, 0.42)",
};

const FOOTPRINT_FADE_S = 12.0;
const TRAIL_S = 6.0;

function rgba(rgb, a) {
  return `rgba(${rgb[0]}, ${rgb[1]}, ${rgb[2]}, ${a})`;
}

export class TopView {
  /** @param {HTMLCanvasElement} canvas */
  constructor(canvas) {
    this.canvas = canvas;
    this.ctx = canvas.getContext("2d");
    this.pixelsPerMetre = 520;
    this.camera = null;          // [x, y] in metres, follows the COM
    this.trail = [];             // [t, x, y]
    this.pushes = [];            // {wall, x, y, direction, dv}
    this.lastWall = null;
    this.resize();
    window.addEventListener("resize", () => this.resize());
    canvas.addEventListener("wheel", (ev) => {
      ev.preventDefault();
      const f = Math.exp(-ev.deltaY * 0.001);
      this.pixelsPerMetre = Math.min(2000, Math.max(80, this.pixelsPerMetre * f));
    }, { passive: false });
  }

  resize() {
    const dpr = window.devicePixelRatio || 1;
    this.width = window.innerWidth;
    this.height = window.innerHeight;
    this.canvas.width = Math.round(this.width * dpr);
    this.canvas.height = Math.round(this.height * dpr);
    this.ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
    this.pixelsPerMetre = Math.max(260, Math.min(620, Math.min(this.width, this.height) * 0.75));
  }

  reset() {
    this.trail = [];
    this.pushes = [];
    this.camera = null;
  }

  addPush(state, notice) {
    if (!state) return;
    this.pushes.push({ wall: performance.now(), x: state.com[0], y: state.com[1],
                       direction: notice.direction_rad ?? 0, dv: notice.delta_v_m_s ?? 0.2 });
  }

  // world -> screen
  sx(x) { return this.cx + (x - this.camera[0]) * this.pixelsPerMetre; }
  sy(y) { return this.cy - (y - this.camera[1]) * this.pixelsPerMetre; }

  poly(points) {
    const ctx = this.ctx;
    ctx.beginPath();
    points.forEach((p, i) => (i ? ctx.lineTo(this.sx(p[0]), this.sy(p[1])) : ctx.moveTo(this.sx(p[0]), this.sy(p[1]))));
    ctx.closePath();
  }

  /** Draw one frame. @param {object|null} state @param {object|null} hello */
  draw(state, hello) {
    const ctx = this.ctx;
    const now = performance.now();
    const dtWall = this.lastWall === null ? 0 : Math.min(0.1, (now - this.lastWall) / 1000);
    this.lastWall = now;
    ctx.fillStyle = "#f6f7f9";
    ctx.fillRect(0, 0, this.width, this.height);
    this.cx = this.width * 0.5 + Math.min(120, this.width * 0.08);
    this.cy = this.height * 0.5;
    if (!state) {
      this.camera = this.camera || [0, 0];
      this.drawGrid();
      return;
    }
    const com = state.com;
    if (!this.camera) this.camera = [com[0], com[1]];
    const k = 1 - Math.exp(-dtWall * 4.0);  // critically smooth follow
    this.camera[0] += (com[0] - this.camera[0]) * k;
    this.camera[1] += (com[1] - this.camera[1]) * k;

    const last = this.trail[this.trail.length - 1];
    if (last && state.time_s < last[0]) this.trail = [];           // a reset
    if (!last || state.time_s - last[0] >= 0.02) this.trail.push([state.time_s, com[0], com[1]]);
    while (this.trail.length && state.time_s - this.trail[0][0] > TRAIL_S) this.trail.shift();

    this.drawGrid();
    if (hello && hello.given_path) this.drawLine(hello.given_path, COLORS.givenPath, 3, []);
    this.drawFootprints(state, hello);
    this.drawSupport(state.support_polygon);
    this.drawPathAhead(state.path_ahead);
    this.drawFeet(state.feet, hello);
    this.drawTrail();
    this.drawPushes(now);
    this.drawCom(state);
    this.drawZmp(state);
    this.drawScaleBar();
    this.drawLegend();
  }

  drawGrid() {
    const ctx = this.ctx;
    const ppm = this.pixelsPerMetre;
    const x0 = this.camera[0] - this.cx / ppm, x1 = this.camera[0] + (this.width - this.cx) / ppm;
    const y0 = this.camera[1] - (this.height - this.cy) / ppm, y1 = this.camera[1] + this.cy / ppm;
    const step = 0.1;
    ctx.lineWidth = 1;
    for (let i = Math.floor(x0 / step); i <= Math.ceil(x1 / step); i++) {
      const major = i % 10 === 0;
      ctx.strokeStyle = major ? COLORS.gridMajor : COLORS.gridMinor;
      const x = Math.round(this.sx(i * step)) + 0.5;
      ctx.beginPath(); ctx.moveTo(x, 0); ctx.lineTo(x, this.height); ctx.stroke();
      if (major) this.gridLabel(`x = ${Math.round(i * step)} m`, x + 4, this.height - 10);
    }
    for (let j = Math.floor(y0 / step); j <= Math.ceil(y1 / step); j++) {
      const major = j % 10 === 0;
      ctx.strokeStyle = major ? COLORS.gridMajor : COLORS.gridMinor;
      const y = Math.round(this.sy(j * step)) + 0.5;
      ctx.beginPath(); ctx.moveTo(0, y); ctx.lineTo(this.width, y); ctx.stroke();
      if (major) this.gridLabel(`y = ${Math.round(j * step)} m`, 364, y - 4);
    }
  }

  gridLabel(text, x, y) {
    const ctx = this.ctx;
    ctx.fillStyle = "rgba(100, 112, 130, 0.8)";
    ctx.font = "11px 'DejaVu Sans', sans-serif";
    ctx.fillText(text, x, y);
  }

  drawLine(points, color, width, dash) {
    if (!points || points.length < 2) return;
    const ctx = this.ctx;
    ctx.save();
    ctx.strokeStyle = color;
    ctx.lineWidth = width;
    ctx.setLineDash(dash);
    ctx.lineJoin = "round";
    ctx.lineCap = "round";
    ctx.beginPath();
    points.forEach((p, i) => (i ? ctx.lineTo(this.sx(p[0]), this.sy(p[1])) : ctx.moveTo(this.sx(p[0]), this.sy(p[1]))));
    ctx.stroke();
    ctx.restore();
  }

  soleCorners(x, y, yaw, length, width) {
    const c = Math.cos(yaw), s = Math.sin(yaw), a = length / 2, b = width / 2;
    return [[a, b], [-a, b], [-a, -b], [a, -b]].map(([u, w]) => [x + c * u - s * w, y + s * u + c * w]);
  }

  drawFootprints(state, hello) {
    const ctx = this.ctx;
    const L = hello ? hello.robot.sole_length_m : 0.1, W = hello ? hello.robot.sole_width_m : 0.072;
    for (const [t, side, x, y, yaw] of state.footprints) {
      const age = Math.max(0, state.time_s - t);
      const alpha = Math.max(0.08, 1 - age / FOOTPRINT_FADE_S);
      const rgb = side === "left" ? COLORS.left : COLORS.right;
      this.poly(this.soleCorners(x, y, yaw, L, W));
      ctx.fillStyle = rgba(rgb, 0.16 * alpha);
      ctx.fill();
      ctx.strokeStyle = rgba(rgb, 0.75 * alpha);
      ctx.lineWidth = 1.2;
      ctx.stroke();
    }
  }

  drawSupport(points) {
    if (!points || points.length < 3) return;
    const ctx = this.ctx;
    this.poly(points);
    ctx.fillStyle = COLORS.support;
    ctx.fill();
    ctx.strokeStyle = COLORS.supportLine;
    ctx.lineWidth = 2;
    ctx.setLineDash([6, 4]);
    ctx.stroke();
    ctx.setLineDash([]);
  }

  drawPathAhead(points) {
    if (!points || points.length < 2) return;
    this.drawLine(points, COLORS.path, 3, [10, 7]);
    const n = points.length;
    const [x1, y1] = points[n - 1], [x0, y0] = points[Math.max(0, n - 3)];
    const a = Math.atan2(y1 - y0, x1 - x0);
    if (!Number.isFinite(a) || (x1 === x0 && y1 === y0)) return;
    const ctx = this.ctx, X = this.sx(x1), Y = this.sy(y1), r = 11;
    ctx.fillStyle = COLORS.path;
    ctx.beginPath();
    ctx.moveTo(X + r * Math.cos(a), Y - r * Math.sin(a));
    ctx.lineTo(X + r * Math.cos(a + 2.5), Y - r * Math.sin(a + 2.5));
    ctx.lineTo(X + r * Math.cos(a - 2.5), Y - r * Math.sin(a - 2.5));
    ctx.closePath();
    ctx.fill();
  }

  drawFeet(feet, hello) {
    const ctx = this.ctx;
    const hmax = hello ? Math.max(hello.robot.max_lift_height_m, 1e-3) : 0.02;
    for (const side of ["left", "right"]) {
      const f = feet[side];
      const rgb = side === "left" ? COLORS.left : COLORS.right;
      const lift = Math.min(1, Math.max(0, f.z / hmax));
      if (!f.contact) {                      // shadow on the floor, the sole raised above it
        this.poly(f.sole);
        ctx.fillStyle = "rgba(20, 30, 45, 0.10)";
        ctx.fill();
        ctx.save();
        ctx.translate(-4 * lift, -8 * lift);
      }
      this.poly(f.sole);
      ctx.fillStyle = rgba(rgb, f.contact ? 0.78 : 0.45);
      ctx.fill();
      ctx.strokeStyle = rgba(rgb, 1);
      ctx.lineWidth = 2;
      if (!f.contact) ctx.setLineDash([5, 3]);
      ctx.stroke();
      ctx.setLineDash([]);
      if (!f.contact) {
        ctx.fillStyle = rgba(rgb, 1);
        ctx.font = "bold 11px 'DejaVu Sans', sans-serif";
        ctx.fillText(`${(f.z * 1000).toFixed(0)} mm`, this.sx(f.x) + 14, this.sy(f.y) - 12);
        ctx.restore();
      }
    }
  }

  drawTrail() {
    if (this.trail.length < 2) return;
    this.drawLine(this.trail.map((p) => [p[1], p[2]]), COLORS.trail, 1.5, []);
  }

  drawPushes(now) {
    const ctx = this.ctx;
    this.pushes = this.pushes.filter((p) => now - p.wall < 1500);
    for (const p of this.pushes) {
      const alpha = 1 - (now - p.wall) / 1500;
      const len = 0.08 + 0.6 * p.dv;                // [m]
      const ex = this.sx(p.x), ey = this.sy(p.y);
      const bx = this.sx(p.x - len * Math.cos(p.direction)), by = this.sy(p.y - len * Math.sin(p.direction));
      ctx.save();
      ctx.globalAlpha = alpha;
      ctx.strokeStyle = COLORS.push;
      ctx.fillStyle = COLORS.push;
      ctx.lineWidth = 5;
      ctx.lineCap = "round";
      ctx.beginPath(); ctx.moveTo(bx, by); ctx.lineTo(ex, ey); ctx.stroke();
      const a = Math.atan2(-(ey - by), ex - bx), r = 16;
      ctx.beginPath();
      ctx.moveTo(ex, ey);
      ctx.lineTo(ex - r * Math.cos(a - 0.45), ey + r * Math.sin(a - 0.45));
      ctx.lineTo(ex - r * Math.cos(a + 0.45), ey + r * Math.sin(a + 0.45));
      ctx.closePath(); ctx.fill();
      ctx.font = "bold 13px 'DejaVu Sans', sans-serif";
      ctx.fillText(`push ${p.dv.toFixed(2)} m/s`, bx + 8, by - 8);
      ctx.restore();
    }
  }

  drawCom(state) {
    const ctx = this.ctx;
    const X = this.sx(state.com[0]), Y = this.sy(state.com[1]);
    const h = state.heading_rad || 0, len = 0.13 * this.pixelsPerMetre;
    ctx.strokeStyle = COLORS.com;
    ctx.lineWidth = 2.5;
    ctx.beginPath(); ctx.moveTo(X, Y); ctx.lineTo(X + len * Math.cos(h), Y - len * Math.sin(h)); ctx.stroke();
    ctx.beginPath(); ctx.arc(X, Y, 9, 0, 2 * Math.PI);
    ctx.fillStyle = "#fff"; ctx.fill(); ctx.stroke();
    ctx.beginPath(); ctx.arc(X, Y, 9, -Math.PI / 2, 0); ctx.lineTo(X, Y); ctx.closePath();
    ctx.fillStyle = COLORS.com; ctx.fill();
    ctx.beginPath(); ctx.arc(X, Y, 9, Math.PI / 2, Math.PI); ctx.lineTo(X, Y); ctx.closePath(); ctx.fill();
  }

  drawZmp(state) {
    const ctx = this.ctx;
    const [dx, dy] = state.zmp_desired, [zx, zy] = state.zmp;
    if (dx !== null && dy !== null) {
      ctx.strokeStyle = COLORS.zmp; ctx.lineWidth = 1.5;
      ctx.beginPath(); ctx.arc(this.sx(dx), this.sy(dy), 7, 0, 2 * Math.PI); ctx.stroke();
    }
    if (zx !== null && zy !== null) {
      ctx.fillStyle = COLORS.zmp;
      ctx.beginPath(); ctx.arc(this.sx(zx), this.sy(zy), 4.5, 0, 2 * Math.PI); ctx.fill();
    }
  }

  drawScaleBar() {
    const ctx = this.ctx, len = 0.1 * this.pixelsPerMetre;
    const x = this.width - 336 - len, y = this.height - 22;
    ctx.fillStyle = "rgba(255,255,255,0.85)";
    ctx.fillRect(x - 8, y - 18, len + 16, 28);
    ctx.strokeStyle = "#1d2430"; ctx.lineWidth = 2;
    ctx.beginPath(); ctx.moveTo(x, y - 4); ctx.lineTo(x, y); ctx.lineTo(x + len, y); ctx.lineTo(x + len, y - 4); ctx.stroke();
    ctx.fillStyle = "#1d2430"; ctx.font = "12px 'DejaVu Sans', sans-serif";
    ctx.fillText("10 cm", x + len / 2 - 16, y - 6);
  }

  drawLegend() {
    const ctx = this.ctx;
    const items = [
      ["com", "COM"], ["zmp", "ZMP"], ["zmpd", "desired ZMP"], ["support", "support polygon"],
      ["path", "path ahead (1 s)"], ["left", "left foot"], ["right", "right foot"],
    ];
    ctx.font = "12px 'DejaVu Sans', sans-serif";
    const widths = items.map(([, label]) => ctx.measureText(label).width + 30);
    const total = widths.reduce((a, b) => a + b, 0) + 16;
    const left = 356, right = this.width - 12;          // between the status card and the window edge
    let x = Math.max(left, left + (right - left - total) / 2), y = 82;
    ctx.fillStyle = "rgba(255,255,255,0.88)";
    ctx.strokeStyle = "#d8dde5";
    ctx.lineWidth = 1;
    ctx.beginPath(); ctx.roundRect(x, y - 14, total, 26, 8); ctx.fill(); ctx.stroke();
    x += 10;
    items.forEach(([kind, label], i) => {
      const mx = x + 8, my = y - 1;
      if (kind === "com") {
        ctx.beginPath(); ctx.arc(mx, my, 6, 0, 2 * Math.PI); ctx.fillStyle = "#fff"; ctx.fill();
        ctx.strokeStyle = COLORS.com; ctx.lineWidth = 2; ctx.stroke();
      } else if (kind === "zmp") {
        ctx.beginPath(); ctx.arc(mx, my, 4.5, 0, 2 * Math.PI); ctx.fillStyle = COLORS.zmp; ctx.fill();
      } else if (kind === "zmpd") {
        ctx.beginPath(); ctx.arc(mx, my, 6, 0, 2 * Math.PI); ctx.strokeStyle = COLORS.zmp; ctx.lineWidth = 1.5; ctx.stroke();
      } else if (kind === "support") {
        ctx.fillStyle = COLORS.support; ctx.fillRect(mx - 8, my - 6, 16, 12);
        ctx.strokeStyle = COLORS.supportLine; ctx.lineWidth = 1.5; ctx.strokeRect(mx - 8, my - 6, 16, 12);
      } else if (kind === "path") {
        ctx.strokeStyle = COLORS.path; ctx.lineWidth = 3; ctx.setLineDash([5, 3]);
        ctx.beginPath(); ctx.moveTo(mx - 9, my); ctx.lineTo(mx + 9, my); ctx.stroke(); ctx.setLineDash([]);
      } else {
        const rgb = kind === "left" ? COLORS.left : COLORS.right;
        ctx.fillStyle = rgba(rgb, 0.78); ctx.fillRect(mx - 9, my - 5, 18, 10);
      }
      ctx.fillStyle = "#1d2430";
      ctx.fillText(label, x + 20, y + 3);
      x += widths[i];
    });
  }
}

/** Strip chart of the speed: commanded (raw), applied (rate-limited) and achieved, last `windowS` seconds.
 *  Speeds are signed (negative: walking backward); the achieved one is the period average when known. */
export class SpeedChart {
  constructor(canvas, windowS = 10) {
    this.canvas = canvas;
    this.ctx = canvas.getContext("2d");
    this.windowS = windowS;
    this.samples = [];           // [t, commanded, applied, achieved]
    const dpr = window.devicePixelRatio || 1;
    this.w = canvas.width; this.h = canvas.height;
    canvas.width = this.w * dpr; canvas.height = this.h * dpr;
    this.ctx.setTransform(dpr, 0, 0, dpr, 0, 0);
  }

  add(state) {
    const last = this.samples[this.samples.length - 1];
    if (last && state.time_s < last[0]) this.samples = [];
    if (last && state.time_s - last[0] < 0.03) return;
    const achieved = state.achieved.speed_avg ?? state.achieved.speed;
    this.samples.push([state.time_s, state.commanded.speed, state.applied.speed, achieved]);
    while (this.samples.length && state.time_s - this.samples[0][0] > this.windowS) this.samples.shift();
  }

  draw(vmax, vmin = -0.15) {
    const ctx = this.ctx, w = this.w, h = this.h, pad = 26;
    ctx.clearRect(0, 0, w, h);
    const top = Math.max(vmax || 0.35, 0.1), bottom = Math.min(vmin ?? -0.15, -0.1) - 0.02;
    const Y = (v) => 6 + (top - v) / (top - bottom) * (h - 18);
    ctx.font = "10px 'DejaVu Sans', sans-serif";
    ctx.lineWidth = 1;
    for (let v = Math.ceil(bottom * 10) / 10; v <= top + 1e-9; v = Math.round((v + 0.1) * 10) / 10) {
      ctx.strokeStyle = v === 0 ? "rgba(90,100,115,0.6)" : "rgba(120,135,155,0.22)";
      ctx.beginPath(); ctx.moveTo(pad, Y(v)); ctx.lineTo(w, Y(v)); ctx.stroke();
      ctx.fillStyle = "#6b7585"; ctx.fillText((v + 0).toFixed(1), 2, Y(v) + 3);
    }
    if (this.samples.length < 2) return;
    const tEnd = this.samples[this.samples.length - 1][0];
    const X = (t) => pad + (1 - (tEnd - t) / this.windowS) * (w - pad);
    const line = (idx, color, width, dash) => {
      ctx.strokeStyle = color; ctx.lineWidth = width; ctx.setLineDash(dash);
      ctx.beginPath();
      this.samples.forEach((s, i) => {
        const v = Math.max(bottom, Math.min(top, s[idx] ?? 0));
        i ? ctx.lineTo(X(s[0]), Y(v)) : ctx.moveTo(X(s[0]), Y(v));
      });
      ctx.stroke(); ctx.setLineDash([]);
    };
    line(1, "#8a94a6", 1.5, [4, 3]);
    line(2, "#8a94a6", 2, []);
    line(3, "#2f6fd6", 2, []);
  }
}
