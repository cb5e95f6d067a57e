"""World files: every bundled world loads; every bad key is one clear error."""


import pytest

from physswarm.scenario import world as worlds

BUNDLED = ["aggregate", "light", "wall_gap5", "wall_gap3", "growth", "replication", "reticulate",
           "large"]


@pytest.mark.parametrize("name", BUNDLED)
def test_bundled_world_loads_and_says_what_it_reproduces(name):
    world = worlds.load(name)
    assert world.name == name and world.description
    assert worlds.resolve_path(name).read_text().startswith("#")


def test_overrides_apply_and_defaults_fill_in():
    world = worlds.load("light", ["p=0", "R=7", 'exchange="program"', "guard=every"])
    assert (world.p, world.R, world.exchange, world.guard) == (0.0, 7.0, "program", "every")
    assert world.w == 0.2 and world.X == 20


def test_world_by_path(tmp_path):
    path = tmp_path / "mine.toml"
    path.write_text("R = 2\nlight = false\n")
    world = worlds.load(str(path))
    assert world.name == "mine" and world.R == 2.0 and not world.light


@pytest.mark.parametrize("override, names", [
    ("nonsense=1", "'nonsense'"),
    ("R=-1", "'R' = -1 is out of range"),
    ("w=1.0", "'w' = 1.0 is out of range: must be 0 < w < 1"),
    ("w=0", "'w'"),
    ("p=true", "'p' = True has the wrong type"),
    ("X=7", "'X'"),
    ("steps=0", "'steps'"),
    ("q=1", "'q'"),
    ("exchange=fast", "'exchange'"),
    ("wall_gap=100", "'wall_gap' = 100"),
    ("wall_x=[50,40]", "'wall_x'"),
    ("start=[0,50]", "'start'"),
    ("light_source=[21]", "'light_source'"),
    ("shadow_transmission=1.5", "'shadow_transmission'"),
    ("dormancy_range=[1,-7]", "'dormancy_range'"),
    ("l=0", "'l'"),
    ("height=99", "'height'"),
])
def test_bad_values_name_the_key_and_range(override, names):
    with pytest.raises(worlds.WorldError) as info:
        worlds.load("light", [override])
    message = str(info.value)
    assert names in message and "\n" not in message


def test_unknown_world_and_bad_toml(tmp_path):
    with pytest.raises(worlds.WorldError, match="unknown world 'nowhere'"):
        worlds.load("nowhere")
    bad = tmp_path / "bad.toml"
    bad.write_text("R = = 3\n")
    with pytest.raises(worlds.WorldError, match="not valid TOML"):
        worlds.load(str(bad))


def test_wall_geometry_matches_the_paper():
    rects = worlds.load("wall_gap3").wall_rects()
    assert len(rects) == 2
    (x0, _, x1, below), (_, above, _, _) = rects
    assert x1 - x0 == pytest.approx(5.0)
    assert above - below == pytest.approx(3.0)
    assert worlds.load("wall_gap5").opening_rows == (48, 52)
    assert worlds.load("wall_gap3").opening_rows == (49, 51)


def test_describe_a_world_without_a_description(tmp_path):
    for text in ("R = 2\n", 'description = ""\nR = 2\n', 'description = "  \\n  "\n'):
        path = tmp_path / "bare.toml"
        path.write_text(text)
        assert worlds.describe(path) == ""
    path.write_text('description = "first line\\nsecond"\n')
    assert worlds.describe(path) == "first line"


def test_keys_of_a_feature_that_is_off_need_not_fit_a_small_lattice():
    small = ["width=10", "height=10", "start=[5, 5]"]
    world = worlds.load("aggregate", small)  # no light, no wall: their defaults do not fit
    assert world.wall_x == [39, 43] and not world.wall
    for given, names in (("wall_x=[39, 43]", "'wall_x'"), ("wall=true", "'wall_x'"),
                         ("light=true", "'light_source'")):
        with pytest.raises(worlds.WorldError, match=names):
            worlds.load("aggregate", [*small, given])


@pytest.mark.parametrize("override, names", [
    ("p=1e308", "'p' = 1e+308 is out of range"), ("l=1e-310", "'l'"), ("r=2000", "'r'"),
    ("bond_damping=1e9", "'bond_damping'"), ("break_force=1e300", "'break_force'"),
    ("dormancy_range=[-9223372036854775807, 9223372036854775807]", "'dormancy_range'"),
    ("steps=100000000", "'steps'"), ("dt=1e-300", "'dt'"), ("damping=1e-300", "'damping'"),
    ("solver_iterations=1", "'solver_iterations'"),
])
def test_numbers_have_finite_bounds(override, names):
    with pytest.raises(worlds.WorldError) as info:
        worlds.load("light", [override])
    assert names in str(info.value)


def test_a_world_file_that_is_not_text(tmp_path):
    path = tmp_path / "noise.toml"
    path.write_bytes(bytes(range(256)) * 4)
    with pytest.raises(worlds.WorldError, match="not a TOML text file"):
        worlds.load(str(path))
