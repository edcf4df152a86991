// The course as SVG: crossings (each with data-cell), tape, barriers, stations with their
// numbers, the depot, the planned route with the station order, and the robot's pose.

export const COLUMNS = 7;
export const ROWS = 10;
export const CELLS = COLUMNS * ROWS;
const GAP = 56; // pixels between neighbouring crossings
const MARGIN = 46;
const NS = "http://www.w3.org/2000/svg";

export const rowCol = (cell) => [Math.floor(cell / COLUMNS), cell % COLUMNS];

function at(cell) {
  const [row, col] = rowCol(cell);
  return [MARGIN + col * GAP, MARGIN + row * GAP];
}

function el(name, attrs, parent) {
  const node = document.createElementNS(NS, name);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, String(v));
  if (parent) parent.appendChild(node);
  return node;
}

// Stations sit on the border; their wall is outward (row 0 is the far side, drawn on top).
function outward(cell) {
  const [row, col] = rowCol(cell);
  if (row === 0) return [0, -1];
  if (row === ROWS - 1) return [0, 1];
  if (col === 0) return [-1, 0];
  if (col === COLUMNS - 1) return [1, 0];
  return [0, 0];
}

export class CourseView {
  constructor(svg, onCellClick) {
    this.svg = svg;
    svg.setAttribute("viewBox", `0 0 ${2 * MARGIN + (COLUMNS - 1) * GAP} ${2 * MARGIN + (ROWS - 1) * GAP}`);
    this.layers = {};
    for (const name of ["tape", "route", "cells", "robot"]) {
      this.layers[name] = el("g", { class: `layer-${name}` }, svg);
    }
    this.cells = [];
    for (let cell = 0; cell < CELLS; cell++) {
      const [x, y] = at(cell);
      const g = el("g", { class: "cell free", "data-cell": cell, transform: `translate(${x} ${y})` }, this.layers.cells);
      el("circle", { r: 13, class: "hit" }, g);
      el("rect", { x: -10, y: -10, width: 20, height: 20, class: "barrier" }, g);
      const label = el("text", { class: "label", "text-anchor": "middle", dy: 4 }, g);
      el("title", {}, g).textContent = `cell ${cell}`;
      g.addEventListener("click", () => onCellClick(cell));
      this.cells.push({ g, label });
    }
    this.robot = el("g", { id: "robot", class: "robot hidden" }, this.layers.robot);
    el("polygon", { points: "14,0 -10,-10 -10,10", class: "body" }, this.robot);
    this.belief = el("g", { id: "belief", class: "robot belief hidden" }, this.layers.robot);
    el("polygon", { points: "14,0 -10,-10 -10,10", class: "body" }, this.belief);
    el("title", {}, this.belief).textContent = "the pilot's belief: the last crossing passed and the heading";
    // Outside the rotated marker, so it reads upright: the drawing itself says what this is.
    this.beliefLabel = el("text", { id: "belief-label", class: "belief-label hidden", "text-anchor": "middle" }, this.layers.robot);
    this.beliefLabel.textContent = "belief";
    this.map = null;
  }

  /** The course's cells (70 characters of x . F), the start cell, and a plan or null. */
  draw(map, start, plan) {
    this.map = map;
    const tape = this.layers.tape;
    tape.replaceChildren();
    for (let row = 0; row < ROWS; row++) {
      const [x0, y] = at(row * COLUMNS);
      el("line", { x1: x0, y1: y, x2: x0 + (COLUMNS - 1) * GAP, y2: y, class: "tape" }, tape);
    }
    for (let col = 0; col < COLUMNS; col++) {
      const [x, y0] = at(col);
      el("line", { x1: x, y1: y0, x2: x, y2: y0 + (ROWS - 1) * GAP, class: "tape" }, tape);
    }
    const order = new Map((plan?.stations || []).map((s, i) => [s, i + 1]));
    const unreachable = new Set((plan?.unreachable || []).map((u) => u.station));
    for (let cell = 0; cell < CELLS; cell++) {
      const symbol = map && map.length === CELLS ? map[cell] : ".";
      const kind = symbol === "x" ? "blocked" : symbol === "F" ? "station" : "free";
      const { g, label } = this.cells[cell];
      const extra = (cell === start ? " depot" : "") + (unreachable.has(cell) ? " unreachable" : "");
      g.setAttribute("class", `cell ${kind}${extra}`);
      label.textContent = cell === start ? "D" : kind === "station" ? String(cell) : "";
      if (kind === "station") {
        const [x, y] = at(cell);
        const [ox, oy] = outward(cell);
        el("line", { x1: x, y1: y, x2: x + ox * 22, y2: y + oy * 22, class: "tape" }, tape);
        const wall = el("g", { class: "station-wall", transform: `translate(${x + ox * 30} ${y + oy * 30})` }, tape);
        el("rect", { x: -12, y: -9, width: 24, height: 18, rx: 3 }, wall);
        const n = order.get(cell);
        el("text", { "text-anchor": "middle", dy: 4 }, wall).textContent = n ? `#${n}` : "";
      }
    }
    this.drawRoute(plan, 0);
  }

  /** The planned route; ``done`` commands of it already driven (shown dimmer). */
  drawRoute(plan, doneCells) {
    const layer = this.layers.route;
    layer.replaceChildren();
    if (!plan || !plan.path || plan.path.length < 2) return;
    const points = plan.path.map((c) => at(c).join(",")).join(" ");
    el("polyline", { points, class: "route", "data-route": "planned" }, layer);
    if (doneCells > 1) {
      const driven = plan.path.slice(0, doneCells).map((c) => at(c).join(",")).join(" ");
      el("polyline", { points: driven, class: "route driven" }, layer);
    }
    plan.stations.forEach((station, i) => {
      const [x, y] = at(station);
      const badge = el("g", { class: "route-order", "data-station": station, transform: `translate(${x + 14} ${y - 14})` }, layer);
      el("circle", { r: 9 }, badge);
      el("text", { "text-anchor": "middle", dy: 4 }, badge).textContent = String(i + 1);
    });
  }

  /** On a real robot, where the pilot believes it is: a crossing and north/east/south/west. */
  drawBelief(cell, heading) {
    if (cell == null) {
      this.belief.classList.add("hidden");
      this.beliefLabel.classList.add("hidden");
      return;
    }
    const [x, y] = at(cell);
    const deg = { north: -90, east: 0, south: 90, west: 180 }[heading] ?? -90;
    this.belief.setAttribute("transform", `translate(${x} ${y}) rotate(${deg})`);
    this.belief.classList.remove("hidden");
    this.beliefLabel.setAttribute("x", x);
    this.beliefLabel.setAttribute("y", y - 16);
    this.beliefLabel.classList.remove("hidden");
  }

  /** The emulator's true pose (metres from crossing 63's corner, heading in radians). */
  drawPose(pose) {
    if (!pose) {
      this.robot.classList.add("hidden");
      return;
    }
    const s = pose.spacing || 0.3;
    const x = MARGIN + (pose.x / s) * GAP;
    const y = MARGIN + (ROWS - 1 - pose.y / s) * GAP;
    const deg = (-pose.heading * 180) / Math.PI;
    this.robot.setAttribute("transform", `translate(${x.toFixed(1)} ${y.toFixed(1)}) rotate(${deg.toFixed(1)})`);
    this.robot.classList.remove("hidden");
    this.robot.classList.toggle("holding", !!pose.holding);
  }
}
