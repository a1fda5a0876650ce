"""pybullet's C output (tf_node.sim.world): the no-inertia warnings of husky.urdf are dropped, the rest is kept."""
import pytest

from tf_node.sim.config import WorldConfig
from tf_node.sim.husky import HuskyWorld
from tf_node.sim.world import WorldError, filter_pybullet_output, quiet_pybullet_output

IMPORTER = "examples/Importers/ImportURDFDemo/BulletUrdfImporter.cpp"
# As pybullet 3.2 prints them: each message follows its header's newline and has none of its own.
NO_INERTIA = (f"b3Warning[{IMPORTER},126]:\nNo inertial data for link, using mass=1, localinertiadiagonal = 1,1,1, "
              f"identity local inertial frameb3Warning[{IMPORTER},126]:\nimu_link")
MISSING_MESH = ("b3Warning[examples/Importers/ImportURDFDemo/UrdfFindMeshFile.h,102]:\n"
                "/tmp/x.urdf:1: cannot find 'nothere.stl' in any directory in urdf path\n")
PARSE_ERROR = f"b3Error[{IMPORTER},121]:\nfailed to parse link"


def test_filter_drops_only_the_no_inertia_warnings_and_the_connect_line():
    text = "argv[0]=\n" + NO_INERTIA + MISSING_MESH + NO_INERTIA + PARSE_ERROR
    assert filter_pybullet_output(text) == MISSING_MESH + PARSE_ERROR
    assert filter_pybullet_output("plain text\n") == "plain text\n"


def test_a_husky_world_loads_silently(capfd):
    world = HuskyWorld(WorldConfig(world="husky"))
    world.reset()
    world.close()
    out, err = capfd.readouterr()
    assert "b3Warning" not in out + err and "No inertial" not in out + err and "argv[0]" not in out + err


def test_a_real_problem_is_still_printed(capfd):
    world = HuskyWorld(WorldConfig(world="husky"))
    capfd.readouterr()
    xml = ('<robot name="x"><link name="a"><visual><geometry><mesh filename="nothere.stl"/></geometry></visual>'
           '</link></robot>')
    with pytest.raises(WorldError, match="'broken'"):
        world.spawn_model("broken", urdf_xml=xml)
    world.close()
    out, err = capfd.readouterr()
    assert "cannot find 'nothere.stl'" in out and "failed to parse link" in out  # printf: stdout


def test_other_output_in_the_window_is_passed_on_to_its_stream(capfd):
    with quiet_pybullet_output():
        print("from python, while redirected")
    out, err = capfd.readouterr()
    assert "from python, while redirected" in out and err == ""
