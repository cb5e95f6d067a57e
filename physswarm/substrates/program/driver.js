// Headless driver for T. Ishida's published browser program (cell_robot2024Project4Final.js).
//
//   node driver.js PROGRAM.js CONFIG.json REPORT.json
//
// Loads the program's text from the path given (it is not part of physswarm), stubs the
// canvas and the page it draws on, seeds Math.random, sets the case's parameters on the
// program's own marked lines (the ones its author edits by hand) and calls its step function,
// nextGeneration(), until the light is reached or `steps` have run. Prints one JSON object:
// the program's goal step, the active modules at the start and, per step, the active and
// dormant module counts and its raw shape figure (CalShape), written to REPORT.json (not to
// standard output, which the program may write to itself). A parameter line that is not
// found is an error naming it: a different version of the program is refused rather than run
// with the wrong case. It stops when the process that started it (CONFIG's `parent`) ends.
"use strict";
const fs = require("fs");
const vm = require("vm");

function fail(message) {
  process.stderr.write(`program driver: ${message}\n`);
  process.exit(2);
}

// An error the program throws (or a syntax error in it) is one line: its message and where,
// the program's line nearest the error in its stack ("at f (PROGRAM.js:12:5)", or for a
// syntax error the stack's first line, "PROGRAM.js:12").
process.on("uncaughtException", (error) => {
  if (!(error instanceof Error)) fail(`the program threw ${String(error)}`);
  const line = String(error.stack || "").split("\n").find((l) => l.includes(programPath));
  const where = line ? line.trim().replace(/^at (.*\()?/, "").replace(/\)$/, "") : "";
  fail(`the program failed: ${error.name}: ${error.message}` + (where ? ` (at ${where})` : ""));
});

// sfc32 seeded through splitmix32: a small, good generator with 2^-32 resolution.
function seededRandom(seed) {
  let s = seed >>> 0;
  const split = () => {
    s = (s + 0x9e3779b9) >>> 0;
    let z = s;
    z = Math.imul(z ^ (z >>> 16), 0x85ebca6b) >>> 0;
    z = Math.imul(z ^ (z >>> 13), 0xc2b2ae35) >>> 0;
    return (z ^ (z >>> 16)) >>> 0;
  };
  let a = split(), b = split(), c = split(), d = split();
  const next = () => {
    const t = (((a + b) >>> 0) + d) >>> 0;
    d = (d + 1) >>> 0;
    a = b ^ (b >>> 9);
    b = (c + (c << 3)) >>> 0;
    c = ((c << 21) | (c >>> 11)) >>> 0;
    c = (c + t) >>> 0;
    return t >>> 0;
  };
  for (let i = 0; i < 16; i++) next();
  return () => next() / 4294967296;
}

// Something that accepts every call and property a 2-D canvas context or a page element gets.
function inert() {
  const target = function () {};
  return new Proxy(target, {
    get: (_, key) => (key === Symbol.toPrimitive ? () => 0 : inert()),
    set: () => true,
    apply: () => inert(),
  });
}

// The case's parameters go on the lines the program marks for editing; each must be found
// exactly once (spaces and tabs aside, so that a re-indented copy still matches).
function edit(text, label, pattern, replacement) {
  const words = pattern.trim().split(/\s+/).map((w) => w.replace(/[.*+?^${}()|[\]\\]/g, "\\$&"));
  const regex = new RegExp(words.join("\\s*"), "g");
  const hits = (text.match(regex) || []).length;
  if (hits !== 1) fail(`program text for ${label} ('${pattern}') found ${hits} times, expected once`);
  return text.replace(regex, () => replacement);
}

const [programPath, configPath, reportPath] = process.argv.slice(2);
if (!programPath || !configPath || !reportPath) fail("usage: node driver.js PROGRAM.js CONFIG.json REPORT.json");
let source, config;
try { source = fs.readFileSync(programPath, "utf8"); } catch (e) { fail(`cannot read program '${programPath}': ${e.message}`); }
try { config = JSON.parse(fs.readFileSync(configPath, "utf8")); } catch (e) { fail(`cannot read config '${configPath}': ${e.message}`); }

source = edit(source, "R", "if (rr<=5.0) {", `if (rr<=${Number(config.R)}) {`);
source = edit(source, "start x", "var xxx =80;", `var xxx =${config.start[0] | 0};`);
source = edit(source, "start y", "var yyy =50;", `var yyy =${config.start[1] | 0};`);
source = edit(source, "q", "((Math.random()*10)<=0.0)", `((Math.random()*10)<=${Number(config.q) * 10})`);
// Two edits for speed that change nothing: the program deep-copies its whole cell array by
// JSON in three sweeps a step, and a plain nested copy gives the same array (numbers and
// arrays only); and after each of the 20 token rounds it copies the token buffer of all
// 10,000 cells, where only module cells can hold tokens (the others stay 0 in both buffers).
source = source.split("JSON.parse(JSON.stringify(cells))").join("__copyCells(cells)");
source = edit(source, "token buffer copy", "for(n=1;n<=20;n++){ cells_tokn[x][y][n]=cells_tokn_next[x][y][n];",
              "if (cells[x][y][k] >= 1) for(n=1;n<=20;n++){ cells_tokn[x][y][n]=cells_tokn_next[x][y][n];");

// The program runs in this script's own global scope, as it would in a page: a separate vm
// context would make every one of its global variables an intercepted property, 100x slower.
Math.random = seededRandom(config.seed);
console.log = () => {};
globalThis.window = {};
globalThis.document = { getElementById: () => inert(), createElement: () => inert() };
globalThis.__copyCells = (cells) => cells.map((column) => column.map((cell) => cell.slice()));
vm.runInThisContext(source, { filename: programPath });
window.onload();

const setup = `
  potenoff = ${Number(config.p)}; lightforce = ${Number(config.l)}; randomforce = ${Number(config.r)};
  light = ${config.light ? 1 : 0};
  lightSource = {x: ${(config.light_source[0] | 0) - 1}, y: ${(config.light_source[1] | 0) - 1}};
  randomCells();
`;
vm.runInThisContext(setup);
if (config.wall) {
  // The program's wall (commented out in the published file): columns wall_x, every row but
  // the opening, on layer 4.
  const [x0, x1] = config.wall_x, [first, last] = config.opening_rows;
  vm.runInThisContext(`
    for (var wx = ${x0}; wx <= ${x1}; wx++) for (var wy = 1; wy <= meshNum; wy++)
      if ((wy < ${first}) || (wy > ${last})) cells[wx][wy][4] = 1;`);
}

const count = vm.runInThisContext("(function (k) { return countPotentialSum(k); })");
const stepOnce = vm.runInThisContext("(function () { nextGeneration(); return [goal, goalstep, iterate]; })");
const shapeOf = vm.runInThisContext("(function (t) { return shapedata[t]; })");
// the active modules' mean x, in the plane coordinates CalShape uses (cells_x / cellSize)
const centroidX = vm.runInThisContext(`(function () {
  let n = 0, sum = 0;
  for (let i = 1; i <= meshNum; i++) for (let j = 1; j <= meshNum; j++)
    if (cells[i][j][2] > 0) { n++; sum += cells_x[i][j] / cellSize; }
  return n ? sum / n : null; })`);
const activeInitial = count(2);
const active = [], dormant = [], shapeRaw = [], centroid = [centroidX()];
let goalStep = null;
for (let t = 1; t <= config.steps; t++) {
  // the process that started this one has ended (a batch killed): nobody reads what follows
  if (config.parent && process.ppid !== config.parent) fail("the process that started it has ended");
  const [goal, step] = stepOnce();
  active.push(count(2));
  dormant.push(count(1));
  const raw = shapeOf(t);
  shapeRaw.push(Number.isFinite(raw) ? raw : null);
  centroid.push(centroidX());
  if (goal === 1) { goalStep = step; if (config.stop_at_light) break; }
}
fs.writeFileSync(reportPath, JSON.stringify({ goal_step: goalStep, active_initial: activeInitial, active, dormant, shape_raw: shapeRaw, centroid_x: centroid }) + "\n");
