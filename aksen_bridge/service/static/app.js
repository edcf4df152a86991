// The dashboard: live state from the WebSocket, actions through the public REST API.
import { ApiError, Live, call, setToken } from "./net.js";
import { CELLS, CourseView } from "./course.js";
import { SensorPlot, renderLink, renderMissions, renderSensors } from "./panels.js";
import { Driver } from "./drive.js";

const $ = (id) => document.getElementById(id);
const START_CELL = { A: 64, B: 68 };

const state = {
  robot: null,
  sensors: null,
  link: null,
  pose: null,
  missions: new Map(), // id -> mission, the queue and the recent history
  session: null,
  editor: { map: "", start: "A", plan: null },
  reports: null, // [wall s, link.reports] of the last link update: the report rate
  rate: null,
};

const course = new CourseView($("course"), cycleCell);
const plot = new SensorPlot($("plot"));

function merge(old, diff) {
  if (diff === null) return null;
  if (old && typeof old === "object" && typeof diff === "object" && !Array.isArray(diff)) {
    return { ...old, ...diff };
  }
  return diff;
}

const STOPPED_BY = {
  api: "an API client",
  dashboard: "the dashboard",
  board: "the board",
  link: "the link",
};

/** "by who because why (when)": the service's own record of the first press, whoever pressed. */
function stopCause(cause) {
  if (!cause) return ": the e-stop is latched";
  const at = new Date(cause.at * 1000).toLocaleTimeString();
  return ` by ${STOPPED_BY[cause.source] || cause.source} because ${cause.reason} (${at})`;
}

function notice(text, kind = "info") {
  const n = $("notice");
  n.textContent = text;
  n.className = `notice ${kind}`;
}

// --- robot status and the e-stop ------------------------------------------------------------

function renderStatus() {
  const r = state.robot;
  const banner = $("status");
  const connected = live.open;
  let text;
  let kind;
  if (!connected) {
    [text, kind] = ["DISCONNECTED from the service: reconnecting...", "down"];
  } else if (!r) {
    [text, kind] = ["connecting...", "down"];
  } else if (r.estop) {
    const held = state.sensors?.estop_hold ? "the board holds the motors at 0" : "waiting for the board to confirm the hold";
    [text, kind] = [`STOPPED${stopCause(r.estop_cause)}; ${held}. Release it to drive again.`, "stopped"];
  } else if (r.mode === "offline") {
    [text, kind] = ["robot OFFLINE: the link to the board is down", "down"];
  } else {
    const m = r.mission ? ` · mission ${r.mission}` : "";
    [text, kind] = [`${r.mode}${m} · motors ${r.motors.join(" / ")} · claw ${r.claw} · queue ${r.queue_length}`, "ok"];
  }
  banner.textContent = text;
  banner.className = `status ${kind}`;
  banner.dataset.mode = connected && r ? (r.estop ? "estopped" : r.mode) : "disconnected";
  document.body.classList.toggle("estopped", !!r?.estop);
  $("release").disabled = !r?.estop;
}

async function estop(how) {
  try {
    const answer = await call("POST", "/estop", { source: "dashboard", reason: `${how} was pressed` });
    state.robot = merge(state.robot, answer.robot);
    if (!answer.confirmed) notice("e-stop latched, but the board has not confirmed it yet", "error");
  } catch (err) {
    notice(`e-stop failed: ${err.message}`, "error");
  }
  renderStatus();
}

async function release() {
  try {
    const answer = await call("POST", "/estop/release");
    state.robot = merge(state.robot, answer.robot);
    notice("e-stop released");
  } catch (err) {
    notice(`release refused: ${err.message}`, "error");
  }
  renderStatus();
}

// --- the course: the running mission's, else the one in the editor ------------------------

function shownMission() {
  const id = state.robot?.mission;
  const m = id ? state.missions.get(id) : null;
  return m && m.state === "running" ? m : null;
}

function drivenCells(plan, done) {
  // Every command but G moves the robot one crossing along the path.
  return 1 + [...(plan.commands || "").slice(0, done)].filter((c) => c !== "G").length;
}

function renderCourse() {
  const m = shownMission();
  const caption = $("course-caption");
  let belief = null;
  if (m && m.plan?.map) {
    const done = m.progress?.done || 0;
    course.draw(m.plan.map, m.plan.start, m.plan);
    course.drawRoute(m.plan, drivenCells(m.plan, done));
    const step = done > 0 ? m.plan.steps[done - 1] : { cell: m.plan.start, heading: "north" };
    if (!state.pose) belief = step;
    caption.textContent = `mission ${m.id}, running` +
      (state.pose ? " · the robot: its true pose (emulator)" : " · the robot: the pilot's belief (hollow)");
  } else {
    const e = state.editor;
    course.draw(e.map, START_CELL[e.start], e.plan);
    caption.textContent = e.plan ? `the plan being edited: ${e.plan.commands.length} commands` : "the map being edited";
  }
  course.drawPose(state.pose);
  course.drawBelief(belief?.cell, belief?.heading);
}

// --- the map editor ---------------------------------------------------------------------------

const CYCLE = { x: ".", ".": "F", F: "x" };
let checkTimer = null;
let checkSerial = 0;

function cycleCell(cell) {
  const e = state.editor;
  if (e.map.length !== CELLS) return notice("fix the map's length before editing cells", "error");
  e.map = e.map.slice(0, cell) + (CYCLE[e.map[cell]] || ".") + e.map.slice(cell + 1);
  $("map").value = e.map;
  scheduleCheck(0);
}

function editorBody() {
  return { map: state.editor.map, start: state.editor.start };
}

function scheduleCheck(delayMs = 200) {
  clearTimeout(checkTimer);
  checkTimer = setTimeout(checkPlan, delayMs);
}

/** Validated as you type: the API plans it, or says what is wrong in its own words. */
async function checkPlan() {
  const serial = ++checkSerial;
  const e = state.editor;
  const error = $("plan-error");
  try {
    const plan = await call("POST", "/plans", editorBody());
    if (serial !== checkSerial) return;
    e.plan = plan;
    error.textContent = "";
    const unreachable = plan.unreachable.map((u) => `${u.station} (${u.reason})`).join("; ");
    $("plan-summary").textContent = `stations ${plan.stations.join(" → ") || "none"} · ` +
      `${plan.commands.length} commands · about ${plan.expected_time_s.toFixed(0)} s` +
      (unreachable ? ` · unreachable: ${unreachable}` : "");
    $("queue").disabled = $("queue-start").disabled = false;
  } catch (err) {
    if (serial !== checkSerial) return;
    e.plan = null;
    error.textContent = err instanceof ApiError && err.field ? `${err.field}: ${err.message}` : err.message;
    $("plan-summary").textContent = "";
    $("queue").disabled = $("queue-start").disabled = true;
  }
  renderCourse();
}

async function queueMission(autostart) {
  try {
    const m = await call("POST", "/missions", { ...editorBody(), autostart });
    state.missions.set(m.id, m);
    notice(`mission ${m.id} queued`);
  } catch (err) {
    notice(`not queued: ${err.message}`, "error");
  }
  renderAll();
}

async function missionAction(action, id) {
  try {
    const m = await call("POST", `/missions/${encodeURIComponent(id)}/${action}`);
    state.missions.set(m.id, { ...state.missions.get(m.id), ...m });
  } catch (err) {
    notice(`${action} refused: ${err.message}`, "error");
  }
  renderAll();
}

// --- the live state -----------------------------------------------------------------------------

function renderAll() {
  renderStatus();
  renderCourse();
  renderSensors($("sensors"), state.sensors);
  renderLink($("link"), state.link, state.robot?.board, state.rate);
  renderMissions($("missions"), state.missions, missionAction);
}

/** The report rate over board time (right in lockstep too), from two link statistics at least
 * half a board second apart; a new link (its count went back) starts over. */
function onLink(link) {
  const boardS = (state.sensors?.board_time_ms ?? 0) / 1000;
  const sample = link?.reports != null ? [boardS, link.reports] : null;
  const last = state.reports;
  if (!sample || !last || sample[1] < last[1] || sample[0] < last[0]) {
    state.reports = sample;
    return;
  }
  if (sample[0] - last[0] >= 0.5) {
    state.rate = (sample[1] - last[1]) / (sample[0] - last[0]);
    state.reports = sample;
  }
}

// Only what changed is drawn again: a button under the pointer must not be replaced between
// its press and its release by a sensor update (ten a second).
function apply(data, whole) {
  if ("robot" in data) state.robot = whole ? data.robot : merge(state.robot, data.robot);
  if ("sensors" in data) {
    state.sensors = whole ? data.sensors : merge(state.sensors, data.sensors);
    plot.add(state.sensors, performance.now() / 1000);
    renderSensors($("sensors"), state.sensors);
  }
  if ("link" in data) {
    const link = whole ? data.link : merge(state.link, data.link);
    if (link) {
      onLink(link);
      state.link = link;
    }
  }
  if ("link" in data || "robot" in data) renderLink($("link"), state.link, state.robot?.board, state.rate);
  if ("pose" in data) {
    state.pose = whole ? data.pose : merge(state.pose, data.pose);
    course.drawPose(state.pose);
  }
  for (const [id, m] of Object.entries(data.mission || {})) {
    if (m === null) state.missions.delete(id);
    else state.missions.set(id, merge(state.missions.get(id), m));
  }
  if ("mission" in data) renderMissions($("missions"), state.missions, missionAction);
  if ("robot" in data || "mission" in data) renderCourse();
  renderStatus();
}

async function resync() {
  // After a (re)connect: the history from the REST API. The WebSocket's snapshot may have
  // overtaken these answers, so the newer of the two wins for each mission.
  try {
    const [robot, list] = await Promise.all([call("GET", "/robot"), call("GET", "/missions?limit=30")]);
    state.robot ??= robot;
    if (robot.link && !state.link) {
      onLink(robot.link);
      state.link = robot.link;
    }
    for (const m of list.missions) {
      const known = state.missions.get(m.id);
      if (!known || known.updated_at < m.updated_at) state.missions.set(m.id, m);
    }
    renderAll();
  } catch (err) {
    if (err.status === 401) askToken();
  }
}

const live = new Live(["robot", "sensors", "mission", "link", "pose"], {
  open() {
    $("conn").textContent = "connected";
    $("conn").className = "conn up";
  },
  message(msg) {
    if (msg.type === "hello") {
      if (state.session && msg.session !== state.session) notice("the service restarted: fresh state loaded");
      state.session = msg.session;
      // Start over: the snapshot that follows brings the live missions, resync the history.
      state.missions = new Map();
      state.robot = null;
      resync();
    } else if (msg.type === "snapshot") {
      apply(msg.data, true);
    } else if (msg.type === "update") {
      apply(msg.data, false);
    } else if (msg.type === "drive" || (msg.type === "error" && msg.seq === 0)) {
      driver.answer(msg);
    }
  },
  close(retryInS) {
    $("conn").textContent = `disconnected: retrying in ${retryInS} s`;
    $("conn").className = "conn down";
    renderStatus();
  },
});

const driver = new Driver(live, call, (text, bad) => {
  $("drive-status").textContent = text;
  $("drive-status").className = bad ? "error" : "";
});

function askToken() {
  const t = prompt("This service needs its API token (see the service's data directory):");
  if (t) {
    setToken(t.trim());
    location.reload();
  } else {
    setToken(null);
    notice("this service needs its API token: reload the page to give it", "error");
  }
}

// --- wiring up ----------------------------------------------------------------------------------

$("estop").addEventListener("click", () => estop("the E-STOP button"));
$("release").addEventListener("click", release);
document.addEventListener("keydown", (event) => {
  if (event.key === "Escape") {
    event.preventDefault();
    estop("the Escape key");
  }
});
$("map").addEventListener("input", () => {
  state.editor.map = $("map").value.replace(/\s+$/, "");
  scheduleCheck();
});
$("start").addEventListener("change", () => {
  state.editor.start = $("start").value;
  scheduleCheck(0);
});
$("queue").addEventListener("click", () => queueMission(false));
$("queue-start").addEventListener("click", () => queueMission(true));
driver.bind(document, $("drive"));

async function init() {
  renderAll();
  try {
    const plan = await call("POST", "/plans", {}); // the service's own course, to edit from
    state.editor.map = plan.map;
    $("map").value = plan.map;
    scheduleCheck(0);
  } catch (err) {
    if (err.status === 401) return askToken();
  }
  live.connect();
}

init();
