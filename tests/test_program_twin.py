"""The published program's behaviours (compat = "program" and its keys), each on a tiny case
checked by hand against the program's text, the preset, the physics substrate's refusal, and
byte-identity with the clean rules when every key is off."""

import hashlib
import os
import shutil
from pathlib import Path

import numpy as np
import pytest

from physswarm.controllers import turing
from physswarm.core import metrics
from physswarm.scenario import world as worlds
from physswarm.core.geometry import HexGrid
from physswarm.substrates.lattice.substrate import program_face_vectors, program_sweep_ranks, program_wall_shadow
from physswarm.runner.run import make_substrate, metrics_csv, run
from physswarm.core.view import LIGHT_LIT, routed_view

PROGRAM_KEYS = {"sweep_order": "program", "revisit": True, "revival": "sweep",
                "revival_ignores_first": True, "potential_on": "cell", "light_frame": "program",
                "exchange": "program", "guard": "program_scan", "candidate": "program",
                "force_division": "program", "goal_cells": "program"}


def substrate(seed=0, **params):
    return make_substrate("lattice", worlds.validate(params), np.random.default_rng(seed))


def occ_of(*faces):
    occ = np.zeros((1, 6), dtype=bool)
    occ[0, list(faces)] = True
    return occ


# --- the program's guard scan and candidate scan (controller options) ---------------------


def guard_codes(*faces):
    return [int(turing.program_guard(occ_of(*faces), np.array([s]))[0]) for s in range(6)]


def test_guard_scan_at_two_neighbours_sees_only_some_faces():
    # Neighbours on faces 0 and 2: the gap (face 1) is the only target, but the scan matches it
    # only when it visits face 2, i.e. from starts 2, 1, 5, 4 (it visits +0, +1, +3, +4).
    assert guard_codes(0, 2) == [turing.REFUSED, 1, 1, turing.REFUSED, 1, 1]
    # Adjacent neighbours 0, 1: any candidate, when the scan visits face 1 (starts 1, 0, 4, 3).
    A, R = turing.ANY_CANDIDATE, turing.REFUSED
    assert guard_codes(0, 1) == [A, A, R, A, A, R]
    assert guard_codes(0, 3) == [R] * 6  # opposite neighbours never move


def test_guard_scan_at_three_neighbours_sees_every_face():
    assert guard_codes(0, 1, 2) == [turing.ANY_CANDIDATE] * 6
    assert guard_codes(0, 1, 3) == [2] * 6  # runs {0, 1} and {3}: the gap between them
    assert guard_codes(0, 2, 4) == [turing.REFUSED] * 6
    assert guard_codes(0) == [turing.ANY_CANDIDATE] * 6  # other counts are not guarded


def test_candidate_scan_keeps_the_last_side_found():
    # One neighbour, on face 0, all else empty; the scan from face 0 visits 0, 1, 3, 0, 4, 3:
    # face 0 is occupied at visits 0 and 3, whose coins pick face 5 (coin 1) then face 1.
    occ, empty = occ_of(0), ~occ_of(0)
    coins = np.array([[1, 0, 0, 0, 0, 0]])
    assert turing.program_candidate(occ, empty, np.array([0]), coins)[0] == 1
    coins = np.array([[1, 0, 0, 1, 0, 0]])
    assert turing.program_candidate(occ, empty, np.array([0]), coins)[0] == 5
    # From face 2 the scan visits 2, 3, 5, 2, 0, 5: face 0 once, at visit 4.
    coins = np.array([[0, 0, 0, 0, 1, 0]])
    assert turing.program_candidate(occ, empty, np.array([2]), coins)[0] == 5
    # a side that is not empty is not kept
    blocked = empty.copy()
    blocked[0, 5] = False
    assert turing.program_candidate(occ, blocked, np.array([2]), coins)[0] == -1


def test_candidate_table_is_the_scan():
    rng = np.random.default_rng(1)
    occ = rng.random((3000, 6)) < 0.5
    empty = ~occ & (rng.random((3000, 6)) < 0.8)
    start, coins = rng.integers(0, 6, 3000), rng.integers(0, 2, (3000, 6)).astype(float)
    np.testing.assert_array_equal(turing.program_candidate(occ, empty, start, coins),
                                  turing._program_candidate_scan(occ, empty, start, coins))


def one_module_view(neighbours, light_dir=(0.0, 0.0)):
    """A view of module 0 with active modules `neighbours` = {face: module}."""
    nb = np.full((1, 6), -1)
    for face, module in neighbours.items():
        nb[0, face] = module
    return routed_view(np.array([0]), nb, np.array([0]), blocked=np.zeros((1, 6), bool),
                       wall=np.zeros((1, 6), bool), linked=np.ones((1, 6), bool),
                       light_dir=np.array([light_dir]), light=np.array([LIGHT_LIT]))


@pytest.mark.parametrize("face, expected", [(5, -np.inf), (1, -np.inf), (4, np.inf),
                                            (2, np.inf), (3, np.inf)])
def test_force_division_by_minus_zero(face, expected):
    # P_i = -0 (the program's value on a cell empty at the exchange), one neighbour with P > 0
    # on `face`, target face 0: (P_k + 0) / -0 is -inf; its weight's sign decides.
    params = turing.TuringParams(force_division="program", r=0.0)
    potential = np.array([-0.0, 2.0])
    heard = np.zeros((1, 6), bool)
    heard[0, face] = True
    nbp = np.where(heard, 2.0, 0.0)
    force = turing.move_force(one_module_view({face: 1}), potential[:1], nbp, heard,
                              np.array([0]), np.zeros(1), params)
    assert force[0] == expected
    clean = turing.move_force(one_module_view({face: 1}), potential[:1], nbp, heard,
                              np.array([0]), np.zeros(1), turing.TuringParams(r=0.0))
    assert np.isfinite(clean[0])


def test_potential_zero_is_negative_as_the_program_computes_it():
    counts = np.zeros((1, 20))
    counts[0, 0], counts[0, 15] = 1, 4  # half = 1, all = 5: 1 - 0.2 * 5 = 0
    assert np.signbit(turing.potential(counts, 0.2, negative_zero=True)[0])
    assert not np.signbit(turing.potential(counts, 0.2)[0])


# --- the lattice's array-order behaviours -------------------------------------------------


def test_sweep_ranks_are_the_programs_four_raster_orders():
    ranks = program_sweep_ranks(HexGrid(4, 4))
    grid = HexGrid(4, 4)
    cell = grid.cell
    assert ranks[0, cell(0, 1)] == 1 and ranks[0, cell(1, 0)] == 4  # columns outer, rows inner
    assert ranks[1, cell(3, 3)] == 0 and ranks[1, cell(3, 2)] == 1  # both backwards
    assert ranks[2, cell(0, 3)] == 0 and ranks[2, cell(1, 3)] == 4  # columns fwd, rows back
    assert ranks[3, cell(3, 0)] == 0 and ranks[3, cell(2, 0)] == 4  # columns back, rows fwd
    for phase in range(4):
        assert sorted(ranks[phase]) == list(range(16))


def test_program_face_vectors_shorten_one_side_face_by_row_parity():
    vectors = program_face_vectors(np.array([False, True]))
    np.testing.assert_allclose(vectors[0, 3], [-0.5, 0.0])  # even row: west face
    np.testing.assert_allclose(vectors[0, 0], [1.0, 0.0])
    np.testing.assert_allclose(vectors[1, 0], [0.5, 0.0])  # odd row: east face
    np.testing.assert_allclose(vectors[1, 3], [-1.0, 0.0])


def test_program_light_is_in_index_coordinates():
    # A module 3 rows below and 4 columns east of the source: the index-space direction is
    # (-4, -3) / 5, where the plane's is (-4 +/- 0.5, -3 sqrt(3)/2) normalised.
    sub = substrate(R=0, start=[25, 54], light_source=[21, 51], light_frame="program")
    sub.sense_light()
    np.testing.assert_allclose(sub.light_dir[0], [-0.8, -0.6])
    dots = sub.view(np.array([0])).light_dots[0]
    # row 53 (0-based) is odd: its east face is (0.5, 0)
    assert dots[0] == pytest.approx(-0.4) and dots[3] == pytest.approx(0.8)


def test_program_wall_shadow_is_one_ray_per_wall_cell_shifted_by_one():
    # Source at cell (1, 1), one wall cell at (3, 1) (0-based col 2, row 0): the ray steps
    # (1, 1/3) from (0, 0), hits (3, 1) at its third step and shades the 0-based cells it
    # passes from there: one down and right of the wall cell, then along the ray to the edge.
    # Six steps of 1/3 add up to 1.9999999999999998 in doubles, JavaScript's too: (6, 1).
    grid = HexGrid(10, 10)
    wall = np.zeros(grid.size, dtype=bool)
    wall[grid.cell(2, 0)] = True
    shade = program_wall_shadow(grid, wall, [1, 1])
    shaded = sorted(zip(*grid.col_row(np.flatnonzero(shade))))
    assert [(int(c), int(r)) for c, r in shaded] == [(3, 1), (4, 1), (5, 1), (6, 1), (7, 2),
                                                      (8, 2)]


def test_revisit_lets_a_module_that_moves_ahead_act_again():
    # Sweep at phase 0 runs by columns forward: a module moving east (face 0) lands on a cell
    # later in the sweep, acts again, and so on until the wrap puts it on column 0.
    for revisit, final_col in [(True, 0), (False, 3)]:
        sub = substrate(R=0, start=[3, 5], width=10, height=10, light=False, wall=False,
                        sweep_order="program", revisit=revisit)
        sub.step_number = 4
        moved = sub.act_in_order(
            np.array([0]), sub._turns(np.array([0]), None), lambda rows: np.zeros(rows.size, int),
            (lambda movers: None) if revisit else None)
        assert sub.grid.col_row(sub.cell[0])[0] == final_col
        assert moved == (8 if revisit else 1)


def dormant_line(**keys):
    """Active module on (3, 5); dormant modules on (4, 5) .. (7, 5) east of it, in a line."""
    sub = substrate(R=0, start=[3, 5], width=10, height=10, light=False, **keys)
    n = 5
    sub.cell = np.array([sub.grid.cell(c, 4) for c in range(2, 7)])
    sub.occupant[:] = -1
    sub.occupant[sub.cell] = np.arange(n)
    sub.active = np.arange(n) < 1
    sub.potential, sub.light_dir = np.zeros(n), np.zeros((n, 2))
    sub.light_code = np.zeros(n, dtype=np.int8)
    sub.step_number = 4  # sweep by columns forward: the line is visited outwards
    return sub


def test_revival_sweep_revives_a_chain_in_one_step():
    sub = dormant_line(revival="sweep", sweep_order="program")
    sub._revive(np.arange(1, 5), np.random.default_rng(0))
    assert sub.active.all()
    sub = dormant_line()
    sub._revive(np.arange(1, 5), np.random.default_rng(0))
    assert sub.active.tolist() == [True, True, False, False, False]


def test_revival_ignores_the_programs_first_module():
    sub = dormant_line(revival_ignores_first=True)
    assert sub.ignored_in_revival == 0
    sub._revive(np.arange(1, 5), np.random.default_rng(0))
    assert not sub.active[1:].any()


def test_first_module_is_the_first_start_cell_by_columns():
    sub = substrate(R=1, start=[10, 11], revival_ignores_first=True)
    col, row = sub.grid.col_row(sub.cell[sub.ignored_in_revival])
    assert (col + 1, row + 1) == (9, 11)  # the west cell: the smallest column


def test_potential_stays_on_the_cell():
    sub = dormant_line(potential_on="cell")
    sub.potential[0] = 3.0
    on_cell = sub._cell_potential(np.array([0]))
    read = on_cell[sub.cell]
    assert read[0] == 3.0 and np.signbit(read[1])  # a cell empty at the exchange: -0
    sub.cell[0], sub.cell[1] = sub.cell[1], sub.cell[0]  # swap: the values stay behind
    read = on_cell[sub.cell]
    assert read[1] == 3.0 and np.signbit(read[0])


def test_exchange_first_reader_is_ranked_by_the_program_sweep():
    sub = substrate(R=1, sweep_order="program")
    sub.step_number = 1  # both backwards: the last cell comes first
    view = sub.view(np.arange(sub.n_modules))
    expected = program_sweep_ranks(sub.grid)[1][sub.cell]
    np.testing.assert_array_equal(view._routing.scan_rank, expected)


# --- the preset, the physics substrate, byte-identity -------------------------------------


@pytest.mark.parametrize("goal_cells", ["hex", "program"])
def test_program_goal_counts_five_of_the_seven_cells(goal_cells):
    # the source at (20, 51), 1-based: 0-based row 50 is even, so the six around it are
    # east and west, (19, 50) and (20, 50) above, (19, 52) and (20, 52) below; the program's
    # countAround counts only those straight above and below in index terms, (20, 50), (20, 52)
    sub = substrate(R=0, start=[60, 60], light_source=[20, 51], goal_cells=goal_cells)
    counted = {(20, 51), (21, 51), (19, 51), (20, 50), (20, 52)}
    for col, row in counted | {(19, 50), (19, 52), (18, 51), (20, 49)}:
        sub.cell[0] = sub.grid.cell(col - 1, row - 1)
        reached = metrics.light_reached(sub.snapshot(0), sub.scene)
        on_hex = np.linalg.norm(sub.grid.centres(sub.cell[:1])[0] - sub.source) <= 1.0 + 1e-6
        assert reached == ((col, row) in counted if goal_cells == "program" else on_hex)


def test_compat_turns_every_behaviour_on_unless_set_alone():
    world = worlds.load("light", ["compat=program"])
    assert {k: world.params[k] for k in PROGRAM_KEYS} == PROGRAM_KEYS
    world = worlds.load("light", ["compat=program", "revisit=false", 'candidate="uniform"'])
    assert world.params["revisit"] is False and world.params["candidate"] == "uniform"
    assert world.params["sweep_order"] == "program"


@pytest.mark.parametrize("override", ["compat=program", "revisit=true", 'light_frame="program"',
                                      'potential_on="cell"', 'sweep_order="program"',
                                      'goal_cells="program"'])
def test_physics_refuses_lattice_only_program_behaviours(override):
    world = worlds.load("light", [override])
    key = override.split("=")[0]
    with pytest.raises(worlds.WorldError, match=f"world key '{key}' .*physics"):
        make_substrate("physics", world, np.random.default_rng(0))


# sha256 of metrics.csv from main before these keys existed (seed 3), so that every key off is
# shown to give the same bytes. Main's metrics later gained the columns `failed` (all 0 here)
# and `steps_since_move`; without them these files hash to a28dfba3... and a48eb329..., as
# main's did before. Then `largest_group_share`, the last column: without it they hash to
# c38e036b... and cb414c19..., as before it.
MAIN_METRICS = {
    ("light", 100): "0cfba0a61f4d333012983f04c42605f0ad7e1a69f5ee36e062a28e0f61182230",
    ("growth", 60): "b05b34ed273fb83e32d56c5e7777b51ba5c22e3139039c25dc266120a05f3744",
}


@pytest.mark.parametrize("name, steps", list(MAIN_METRICS))
def test_every_key_off_gives_mains_bytes(name, steps):
    result = run(worlds.load(name, [f"steps={steps}"]), substrate="lattice", seed=3,
                 progress=False)
    digest = hashlib.sha256(metrics_csv(result.rows).encode()).hexdigest()
    assert digest == MAIN_METRICS[name, steps]


# --- the preset against the program's own figures (statistical regression) ----------------
# Program side (physswarm program, seeds 1-5): p = 0 reaches the light in 522, 515, 489, 473,
# 489 steps, mean shape index 2.34, 2.29, 2.22, 2.27, 2.38; the standard case in 1607-1879
# steps (median 1750), i.e. 59 cells in ~1750 steps. The clean rules take 262 and 1064 steps.


def test_preset_p0_reaches_the_light_like_the_program():
    runs = [run(worlds.load("light", ["compat=program", "p=0", "steps=1500"]),
                substrate="lattice", seed=seed, progress=False).summary for seed in (1, 2, 3)]
    steps = np.median([r["steps_to_light"] for r in runs])
    shape = np.median([r["shape_index_mean"] for r in runs])
    assert 489 * 0.9 <= steps <= 489 * 1.1  # the program's median, within 10%
    assert abs(shape - 2.29) <= 0.06


def test_preset_standard_case_moves_at_the_programs_pace():
    # 600 steps of the standard case, seeds 1-3: the program's group moves 15.5, 15.7 and 16.0
    # cells west (physswarm program, the driver's centroid), the clean rules' 31.6, 29.5, 29.5,
    # the preset's 14.3, 14.1, 15.4.
    travelled, shapes = [], []
    world = worlds.load("light", ["compat=program"])
    for seed in (1, 2, 3):
        rng = np.random.default_rng(seed)
        sub = make_substrate("lattice", world, rng)
        start = sub.grid.centres(sub.cell[sub.active]).mean(axis=0)[0]
        for _ in range(600):
            sub.step(rng)
            shapes.append(metrics.shape(sub.grid.centres(sub.cell[sub.active]))[0])
        travelled.append(start - sub.grid.centres(sub.cell[sub.active]).mean(axis=0)[0])
    assert abs(np.mean(travelled) - 15.7) <= 0.15 * 15.7
    assert 1.0 <= np.mean(shapes) <= 1.35


# --- the headless harness, on a stand-in with the program's marked lines -------------------

STAND_IN = """
var iterate = 0, goal = 0, goalstep = 0, shapedata = [], potenoff, lightforce, randomforce;
var light, lightSource, meshNum = 100, cells = [], cells_tokn = [], cells_tokn_next = [];
var radius = 0, start = [], cellSize = 8, cells_x = [];
for (var a = 0; a <= 100; a++) {
  cells[a] = []; cells_x[a] = [];
  for (var b = 0; b <= 100; b++) { cells[a][b] = [0, 0, 0]; cells_x[a][b] = 8 * a; }
}
cells[3][4][2] = 1;
window.onload = function () {};
function randomCells() {
  var xxx =80; var yyy =50; var rr = 1;
  if (rr<=5.0) { radius = 1; }
  start = [xxx, yyy];
  if (((Math.random()*10)<=0.0)) {}
}
function copy() { for(n=1;n<=20;n++){ cells_tokn[x][y][n]=cells_tokn_next[x][y][n]; } }
function countPotentialSum(k) { return k == 2 ? 7 : 0; }
function nextGeneration() {
  iterate = iterate + 1;
  shapedata[iterate] = potenoff + Math.random() + start[0] / 1000;
  if (iterate == 4) { goal = 1; goalstep = iterate; }
}
"""


@pytest.fixture
def node():
    """The harness runs on Node.js: .ci/run installs it; elsewhere its tests skip without it."""
    if shutil.which("node") is None:
        if os.environ.get("CI"):
            pytest.fail("Node.js is not installed: .ci/run must install Debian's nodejs")
        pytest.skip("no Node.js here (apt-get install nodejs) to run the harness")


def test_harness_sets_the_case_seeds_and_counts_as_we_do(tmp_path, node):
    from physswarm.substrates.program.harness import run_program

    program = tmp_path / "stand_in.js"
    program.write_text(STAND_IN)
    world = worlds.load("light", ["p=3", "start=[70, 50]"])
    one, again = (run_program(program, world, seed=5) for _ in range(2))
    other = run_program(program, world, seed=6)
    assert one["program_goal_step"] == 4 and one["steps_to_light"] == 3
    assert one == again and one["shape_index_mean"] != other["shape_index_mean"]
    assert one["centroid_x"] == [3.0] * 5  # its one module on column 3, from step 0
    # shape: (p + u + 0.07) / compact distance of 7 modules, u the seeded uniform draws
    assert 3.07 / metrics.compact_mean_distance(7) < one["shape_index_mean"]
    assert one["shape_index_mean"] < 4.07 / metrics.compact_mean_distance(7)


@pytest.mark.parametrize("writes", [
    'process.stdout.write("a line of the program\\n");',
    'var _next = nextGeneration;\n'
    'nextGeneration = function () { process.stdout.write("{"); _next(); };',
])
def test_a_program_that_writes_to_standard_output_runs_as_one_that_does_not(tmp_path, node,
                                                                           writes):
    from physswarm.substrates.program.harness import run_program

    quiet, loud = tmp_path / "quiet.js", tmp_path / "loud.js"
    quiet.write_text(STAND_IN)
    loud.write_text(STAND_IN + writes + "\n")
    world = worlds.load("light", ["p=3"])
    assert run_program(loud, world, seed=5) == run_program(quiet, world, seed=5)


def test_a_program_that_ends_the_driver_early_is_one_error(tmp_path, node):
    from physswarm.substrates.program.harness import ProgramError, run_program

    program = tmp_path / "exits.js"
    program.write_text(STAND_IN + "process.exit(0);\n")
    with pytest.raises(ProgramError, match="ended before the driver wrote its report"):
        run_program(program, worlds.load("light"), seed=1)


def test_harness_refuses_a_program_without_the_marked_lines(tmp_path, node):
    from physswarm.substrates.program.harness import ProgramError, run_program

    program = tmp_path / "other.js"
    program.write_text(STAND_IN.replace("var xxx =80;", "var xxx = 81;"))
    with pytest.raises(ProgramError, match="start x"):
        run_program(program, worlds.load("light"), seed=1)


@pytest.mark.parametrize("statement, message", [
    # a line of the program that mentions an error is not the message
    ('throw new Error("Error: a line of the program");',
     "the program failed: Error: Error: a line of the program (at {program}:"),
    ("iterate = undefined.step;", "the program failed: TypeError: Cannot read properties of "
                                  "undefined (reading 'step') (at {program}:"),
    ("iterate = = 1;", "the program failed: SyntaxError: Unexpected token '=' (at {program}:"),
    ('throw "a string";', "the program threw a string"),
])
def test_a_programs_javascript_error_is_its_message_and_where(tmp_path, node, statement,
                                                              message):
    from physswarm.substrates.program.harness import ProgramError, run_program

    program = tmp_path / "failing.js"
    program.write_text(STAND_IN.replace("iterate = iterate + 1;", statement))
    with pytest.raises(ProgramError) as info:
        run_program(program, worlds.load("light"), seed=1)
    text = str(info.value)
    assert "\n" not in text and text.startswith("program driver: "), text
    assert message.format(program=program) in text, text


def test_the_program_stops_when_the_process_that_started_it_is_killed(tmp_path, node):
    import signal
    import subprocess
    import sys
    import time

    program = tmp_path / "endless.js"  # about a millisecond a step, never at its goal
    program.write_text(STAND_IN.replace("iterate == 4", "iterate == -1").replace(
        "iterate = iterate + 1;", "iterate = iterate + 1; for (var z = 0; z < 1e6; z++) {}"))
    worker = subprocess.Popen([sys.executable, "-c", f"""
from physswarm.scenario import world as worlds
from physswarm.substrates.program.harness import run_program
run_program({str(program)!r}, worlds.load("light", ["steps=1000000"]), seed=1)
"""])
    try:
        deadline = time.time() + 30
        while not (children := _children(worker.pid)) and time.time() < deadline:
            time.sleep(0.1)
        assert len(children) == 1, children
        worker.kill()  # SIGKILL: no cleanup of its own
        worker.wait()
        deadline = time.time() + 15
        while Path(f"/proc/{children[0]}").exists() and time.time() < deadline:
            time.sleep(0.1)
        left = Path(f"/proc/{children[0]}").exists()
        if left:
            os.kill(children[0], signal.SIGKILL)
        assert not left, "the program outlived the process that started it"
    finally:
        worker.kill()


def _children(pid: int) -> list[int]:
    found = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            if int(stat.read_text().rsplit(")", 1)[1].split()[1]) == pid:
                found.append(int(stat.parent.name))
        except (OSError, ValueError):
            continue
    return found


# --- the program's runs in the run store and the twin comparison ---------------------------


def test_program_runs_go_through_the_store_keyed_by_the_programs_content(tmp_path, node):
    from physswarm.batch import sweep as batch
    from physswarm.batch.executor import Executor, execute
    from physswarm.batch.store import Store

    program = tmp_path / "stand_in.js"
    program.write_text(STAND_IN)
    copy = tmp_path / "elsewhere" / "copy.js"
    copy.parent.mkdir()
    copy.write_text(STAND_IN)
    changed = tmp_path / "changed.js"
    changed.write_text(STAND_IN.replace("iterate == 4", "iterate == 5"))
    store = Store(tmp_path / "store")
    rows = batch.sweep("light", {"p": [2, 3]}, [1, 2], tmp_path / "runs.csv", ("program",),
                       store=store, executor=Executor(workers=1), program=program)
    assert [(r["p"], r["seed"], r["steps_to_light"]) for r in rows] == [
        (2, 1, 3), (2, 2, 3), (3, 1, 3), (3, 2, 3)]
    keys = batch.plan("light", {"p": [2, 3]}, [1, 2], ("program",), program=program)
    again = batch.plan("light", {"p": [2, 3]}, [1, 2], ("program",), program=copy)
    other = batch.plan("light", {"p": [2, 3]}, [1, 2], ("program",), program=changed)
    assert [k.digest for k in keys] == [k.digest for k in again]  # the same text elsewhere
    assert not {k.digest for k in keys} & {k.digest for k in other}
    assert execute(again, store, Executor(workers=1), progress=False) == 0
    stored = store.get(keys[0])
    assert [r["step"] for r in stored.rows] == [1, 2, 3, 4]
    assert [r["light_reached"] for r in stored.rows] == [0, 0, 1, 1]
    assert stored.summary["substrate"] == "program" and stored.summary["modules_initial"] == 7


def test_program_substrate_needs_a_program_and_a_world_it_has_lines_for(tmp_path, node):
    from physswarm.batch import sweep as batch

    program = tmp_path / "stand_in.js"
    program.write_text(STAND_IN)
    with pytest.raises(worlds.WorldError, match="needs --program"):
        batch.plan("light", {}, [1], ("program",))
    with pytest.raises(worlds.WorldError, match="--set w: the program has no such setting"):
        batch.plan("light", {}, [1], ("program",), overrides=["w=0.3"], program=program)
    with pytest.raises(worlds.WorldError, match="does not exist"):
        batch.plan("light", {}, [1], ("program",), program=tmp_path / "missing.js")


def test_twin_compares_medians_side_by_side(tmp_path, node):
    from physswarm.batch.store import Store
    from physswarm.analysis import twin as compare

    program = tmp_path / "stand_in.js"
    program.write_text(STAND_IN)
    rows_file = tmp_path / "rows.toml"
    rows_file.write_text('[defaults]\nseeds = 2\nsteps_tolerance = 0.5\n'
                         '[[row]]\nname = "short"\nworld = "light"\nset = { steps = 4 }\n'
                         '[[row]]\nname = "shorter"\nworld = "light"\nset = { steps = 2 }\n')
    rows = compare.load(rows_file)
    results = compare.compare(rows, program, [1, 2], tmp_path / "out", Store(tmp_path / "s"),
                              progress=False)
    # the stand-in reaches its goal after 3 steps; the lattice's group is far from the light
    # and runs all its steps: 4/3 is within 50%, 2 steps against the program's 2 as well
    short, shorter = results
    assert (short["program_steps"], short["lattice_steps"], short["lattice_reached"]) == (3, 4, 0)
    assert short["ratio"] == pytest.approx(4 / 3) and shorter["program_steps"] == 2
    table = (tmp_path / "out" / "twin.md").read_text()
    assert "| short | 3 [3-3] | 4 [4-4] | 1.333 |" in table
    assert (tmp_path / "out" / "twin.csv").read_text().startswith("row,seeds,program_steps")


@pytest.mark.parametrize("text, message", [
    ('[[row]]\nname = "a"\nworld = "light"\nset = { nonsense = 1 }\n', "row 'a', key 'set'"),
    ('[[row]]\nname = "a"\n', "row 'a', key 'world': missing"),
    ('[[row]]\nname = "a"\nworld = "light"\ncolour = 1\n', "row 'a', key 'colour'"),
    ('[defaults]\nseeds = 0\n[[row]]\nname = "a"\nworld = "light"\n', "'seeds'"),
    ('[[row]]\nname = "a"\nworld = "light"\n[[row]]\nname = "a"\nworld = "light"\n',
     "row 'a': the name is used twice"),
])
def test_a_malformed_rows_file_is_one_line_naming_the_row_and_key(tmp_path, text, message):
    from physswarm.analysis import twin as compare

    rows_file = tmp_path / "rows.toml"
    rows_file.write_text(text)
    with pytest.raises(worlds.WorldError, match=message) as caught:
        compare.load(rows_file)
    assert "\n" not in str(caught.value)


def test_the_bundled_rows_are_the_issues_seventeen():
    from physswarm.analysis import twin as compare

    rows = compare.load()
    assert len(rows.rows) == 17 and rows.seeds == 10
    assert {r.world_name for r in rows.rows} == {"light", "wall_gap3", "wall_gap5"}


def test_the_ablation_switches_each_behaviour_alone_and_all_but_one():
    from physswarm.analysis import twin as compare

    configurations = dict(compare.configurations())
    assert len(configurations) == 2 + 2 * len(PROGRAM_KEYS)
    clean = worlds.load("light").params
    for key, value in PROGRAM_KEYS.items():
        alone = worlds.load("light", configurations[f"{key} alone"]).params
        assert {k for k in PROGRAM_KEYS if alone[k] != clean[k]} == {key}
        assert alone[key] == value
        but = worlds.load("light", configurations[f"all but {key}"]).params
        assert {k for k in PROGRAM_KEYS if but[k] == clean[k]} == {key}
    everything = worlds.load("light", configurations["all"]).params
    assert all(everything[k] == v for k, v in PROGRAM_KEYS.items())
    assert worlds.load("light", configurations["none"]).params == clean
