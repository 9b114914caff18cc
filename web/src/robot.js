// The top view of the robot, drawn on a Canvas 2D: the reference path and
// its moving target, each run's trail and chassis (to scale: half-length L1
// along the body x_r axis, half-width L2 along y_r), the four wheels with
// the axes of the rollers on the ground, the heading, and per-wheel torque
// bars against the limit. `mecanum animate` draws the same picture
// (crates/mecanum-plot/src/animation.rs).

import { rowAt } from "./trace.js";

/**
 * The wheels' colours in every figure of the project (tau1..tau4): a palette
 * no controller uses. The page replaces these with project.json's, which
 * come from the figures (mecanum-plot's `wheel_hex`).
 */
export const WHEEL_COLORS = ["#17becf", "#bcbd22", "#e377c2", "#393b79"];

/**
 * Wheel i (1..4) of the kinematics J+ (docs/model.md §2): its corner of the
 * chassis in body axes and the direction of its ground rollers' axes. The
 * wheels roll along y_r; wheel 1 is at (+L1, +L2), then counter-clockwise.
 */
export const WHEELS = [
  { corner: [1, 1], roller: [-1, 1] },
  { corner: [-1, 1], roller: [1, 1] },
  { corner: [-1, -1], roller: [-1, 1] },
  { corner: [1, -1], roller: [1, 1] },
];

/** The world box every trace and the robot fit in: [xmin, xmax, ymin, ymax]. */
export function worldBox(traces, geometry) {
  let box = [Infinity, -Infinity, Infinity, -Infinity];
  for (const { trace } of traces) {
    for (const [cx, cy] of [["x", "y"], ["x_ref", "y_ref"]]) {
      const xs = trace.data[cx];
      const ys = trace.data[cy];
      for (let i = 0; i < trace.rows; i++) {
        if (!Number.isFinite(xs[i]) || !Number.isFinite(ys[i])) continue;
        box = [Math.min(box[0], xs[i]), Math.max(box[1], xs[i]), Math.min(box[2], ys[i]), Math.max(box[3], ys[i])];
      }
    }
  }
  const pad = Math.hypot(geometry.L1, geometry.L2) + 0.3;
  return [box[0] - pad, box[1] + pad, box[2] - pad, box[3] + pad];
}

/** World-to-pixel map of `box` into the `w` x `h` area at (x0, y0), aspect kept, y up. */
export function fit(box, x0, y0, w, h) {
  const s = Math.min(w / (box[1] - box[0]), h / (box[3] - box[2]));
  const cx = (box[0] + box[1]) / 2;
  const cy = (box[2] + box[3]) / 2;
  return {
    scale: s,
    px: (x) => x0 + w / 2 + (x - cx) * s,
    py: (y) => y0 + h / 2 - (y - cy) * s,
  };
}

function torqueBarsWidth(runs) {
  return 44 + 64 * runs;
}

/** The world-to-pixel map of a frame of `width` x `height` with `runs` runs' torque bars. */
export function viewMap(width, height, runs, box) {
  return fit(box, 10, 30, width - torqueBarsWidth(runs) - 20, height - 40);
}

/** Where the chassis corner (sx, sy) of a robot at pose (x, y, theta) is, in world coordinates. */
export function bodyToWorld(x, y, theta, bx, by) {
  const c = Math.cos(theta);
  const s = Math.sin(theta);
  return [x + c * bx - s * by, y + s * bx + c * by];
}

/**
 * Draws one frame at time `t`.
 * traces: [{ label, color, trace }]; geometry: { L1, L2, r }; torqueLimit in N m.
 */
export function drawFrame(ctx, width, height, traces, t, geometry, torqueLimit, box) {
  ctx.save();
  ctx.fillStyle = "#ffffff";
  ctx.fillRect(0, 0, width, height);
  if (!traces.length) {
    ctx.fillStyle = "#666";
    ctx.font = "16px sans-serif";
    ctx.fillText("Run a scenario or open a trace CSV", 20, 30);
    ctx.restore();
    return;
  }
  const barsWidth = torqueBarsWidth(traces.length);
  const map = viewMap(width, height, traces.length, box);
  grid(ctx, map, box);
  // The reference path (the first trace's), then the target at t.
  const ref = traces[0].trace;
  polyline(ctx, ref.data.x_ref, ref.data.y_ref, ref.rows, map, "#000000", 1, [6, 4]);
  const k = rowAt(ref, t);
  const [tx, ty] = [map.px(ref.data.x_ref[k]), map.py(ref.data.y_ref[k])];
  ctx.strokeStyle = "#000";
  ctx.lineWidth = 2;
  ctx.beginPath();
  ctx.arc(tx, ty, 6, 0, 2 * Math.PI);
  ctx.stroke();
  const th = ref.data.theta_ref[k];
  arrow(ctx, tx, ty, tx + 22 * Math.cos(th), ty - 22 * Math.sin(th), "#000");
  for (const { color, trace } of traces) {
    const i = rowAt(trace, t);
    polyline(ctx, trace.data.x, trace.data.y, i + 1, map, color, 2, []);
    robot(ctx, map, trace.data.x[i], trace.data.y[i], trace.data.theta[i], geometry, color);
  }
  bars(ctx, width - barsWidth - 4, 30, barsWidth, height - 60, traces, t, torqueLimit);
  ctx.fillStyle = "#000";
  ctx.font = "bold 15px sans-serif";
  ctx.fillText(`t = ${t.toFixed(2)} s`, 12, 20);
  ctx.font = "13px sans-serif";
  let lx = 110;
  for (const { label, color } of traces) {
    ctx.fillStyle = color;
    ctx.fillRect(lx, 9, 14, 14);
    ctx.fillStyle = "#000";
    ctx.fillText(label, lx + 18, 20);
    lx += 28 + ctx.measureText(label).width;
  }
  ctx.fillStyle = "#000";
  ctx.font = "12px sans-serif";
  ctx.fillText("- - reference   o target (heading)", 12, height - 6);
  ctx.restore();
}

function grid(ctx, map, box) {
  ctx.strokeStyle = "#eeeeee";
  ctx.lineWidth = 1;
  ctx.fillStyle = "#888";
  ctx.font = "11px sans-serif";
  for (let x = Math.ceil(box[0]); x <= box[1]; x++) {
    ctx.beginPath();
    ctx.moveTo(map.px(x), map.py(box[2]));
    ctx.lineTo(map.px(x), map.py(box[3]));
    ctx.stroke();
    ctx.fillText(`${x} m`, map.px(x) + 2, map.py(box[2]) - 3);
  }
  for (let y = Math.ceil(box[2]); y <= box[3]; y++) {
    ctx.beginPath();
    ctx.moveTo(map.px(box[0]), map.py(y));
    ctx.lineTo(map.px(box[1]), map.py(y));
    ctx.stroke();
  }
}

function polyline(ctx, xs, ys, n, map, color, width, dash) {
  ctx.strokeStyle = color;
  ctx.lineWidth = width;
  ctx.setLineDash(dash);
  ctx.beginPath();
  let started = false;
  for (let i = 0; i < n; i++) {
    if (!Number.isFinite(xs[i]) || !Number.isFinite(ys[i])) continue;
    if (started) ctx.lineTo(map.px(xs[i]), map.py(ys[i]));
    else ctx.moveTo(map.px(xs[i]), map.py(ys[i]));
    started = true;
  }
  ctx.stroke();
  ctx.setLineDash([]);
}

function arrow(ctx, x0, y0, x1, y1, color) {
  const a = Math.atan2(y1 - y0, x1 - x0);
  ctx.strokeStyle = color;
  ctx.fillStyle = color;
  ctx.lineWidth = 2;
  ctx.beginPath();
  ctx.moveTo(x0, y0);
  ctx.lineTo(x1, y1);
  ctx.stroke();
  ctx.beginPath();
  ctx.moveTo(x1, y1);
  ctx.lineTo(x1 - 8 * Math.cos(a - 0.4), y1 - 8 * Math.sin(a - 0.4));
  ctx.lineTo(x1 - 8 * Math.cos(a + 0.4), y1 - 8 * Math.sin(a + 0.4));
  ctx.closePath();
  ctx.fill();
}

/** A closed polygon of body-frame points (metres) of a robot at (x, y, theta). */
function bodyPolygon(ctx, map, x, y, theta, points) {
  ctx.beginPath();
  points.forEach(([bx, by], j) => {
    const [wx, wy] = bodyToWorld(x, y, theta, bx, by);
    if (j === 0) ctx.moveTo(map.px(wx), map.py(wy));
    else ctx.lineTo(map.px(wx), map.py(wy));
  });
  ctx.closePath();
}

function robot(ctx, map, x, y, theta, g, color) {
  if (![x, y, theta].every(Number.isFinite)) return;
  const { L1, L2, r } = g;
  bodyPolygon(ctx, map, x, y, theta, [[L1, L2], [-L1, L2], [-L1, -L2], [L1, -L2]]);
  ctx.fillStyle = color + "33";
  ctx.fill();
  ctx.strokeStyle = color;
  ctx.lineWidth = 2;
  ctx.stroke();
  // Wheels: 2r along y_r (the rolling direction), 0.8 r wide, centred on the corners.
  const hw = 0.4 * r;
  WHEELS.forEach(({ corner, roller }, i) => {
    const cx = corner[0] * L1;
    const cy = corner[1] * L2;
    bodyPolygon(ctx, map, x, y, theta, [[cx - hw, cy - r], [cx + hw, cy - r], [cx + hw, cy + r], [cx - hw, cy + r]]);
    ctx.fillStyle = "#444";
    ctx.fill();
    // Roller axes at 45 degrees across the wheel.
    ctx.strokeStyle = WHEEL_COLORS[i];
    ctx.lineWidth = 1.5;
    for (const off of [-0.6, 0, 0.6]) {
      const [ax, ay] = bodyToWorld(x, y, theta, cx - roller[0] * hw * 0.9, cy + off * r - roller[1] * hw * 0.9);
      const [bx, by] = bodyToWorld(x, y, theta, cx + roller[0] * hw * 0.9, cy + off * r + roller[1] * hw * 0.9);
      ctx.beginPath();
      ctx.moveTo(map.px(ax), map.py(ay));
      ctx.lineTo(map.px(bx), map.py(by));
      ctx.stroke();
    }
  });
  // Heading: the body x_r axis, from the centre.
  const [hx, hy] = bodyToWorld(x, y, theta, L1 + 0.15, 0);
  arrow(ctx, map.px(x), map.py(y), map.px(hx), map.py(hy), color);
}

function bars(ctx, x0, y0, w, h, traces, t, limit) {
  ctx.fillStyle = "#000";
  ctx.font = "12px sans-serif";
  ctx.fillText("wheel torques", x0 + 4, y0 - 8);
  const mid = y0 + h / 2;
  const half = h / 2 - 14;
  ctx.strokeStyle = "#999";
  ctx.lineWidth = 1;
  ctx.setLineDash([4, 3]);
  for (const yy of [mid - half, mid + half]) {
    ctx.beginPath();
    ctx.moveTo(x0 + 30, yy);
    ctx.lineTo(x0 + w, yy);
    ctx.stroke();
  }
  ctx.setLineDash([]);
  ctx.fillStyle = "#555";
  ctx.fillText(`+${limit}`, x0, mid - half + 4);
  ctx.fillText(`-${limit}`, x0, mid + half + 4);
  ctx.fillText("0", x0 + 14, mid + 4);
  traces.forEach(({ color, trace }, j) => {
    const i = rowAt(trace, t);
    const bx = x0 + 36 + j * 64;
    for (let wheel = 0; wheel < 4; wheel++) {
      const tau = trace.data[`tau${wheel + 1}`][i];
      const v = Math.max(-1, Math.min(1, tau / limit));
      ctx.fillStyle = WHEEL_COLORS[wheel];
      const top = v >= 0 ? mid - v * half : mid;
      ctx.fillRect(bx + wheel * 13, top, 10, Math.max(1, Math.abs(v) * half));
    }
    ctx.fillStyle = color;
    ctx.fillRect(bx, mid + half + 8, 49, 4);
  });
  ctx.strokeStyle = "#000";
  ctx.beginPath();
  ctx.moveTo(x0 + 30, mid);
  ctx.lineTo(x0 + w, mid);
  ctx.stroke();
}
