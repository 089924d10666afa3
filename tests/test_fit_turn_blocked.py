"""A turn that something beside the robot blocks is over (the campaign's hospital 118 stood for
ever in FIT: moved 0.2 m towards another spot of the start area, beside a wall, the robot could
not turn, and the turn never ended). The planner says STATE_ERROR when the drive cannot turn;
the task manager then moves the robot to another spot, as after a full turn."""
from __future__ import annotations

from emc.config import load_config
from emc.planner.path_planner import PathPlanner
from emc.tasks.hospital import HospitalTaskManager
from emc.world_model import Mode, Status, WorldModel

CONFIG = load_config()


def _rotating(drive_status: Status) -> tuple[PathPlanner, WorldModel]:
    planner, world = PathPlanner(CONFIG), WorldModel()
    world.planner_mode = Mode.PP_MODE_ROTATE
    world.drive_status = Status.STATE_BUSY
    planner.step(world)                       # entered: the turn starts
    world.drive_status = drive_status
    planner.step(world)
    return planner, world


def test_a_blocked_turn_is_an_error_and_a_free_one_goes_on():
    assert _rotating(Status.STATE_ERROR)[1].planner_status == Status.STATE_ERROR
    assert _rotating(Status.STATE_BUSY)[1].planner_status == Status.STATE_BUSY


def test_in_fit_a_blocked_turn_moves_the_robot_to_another_spot():
    task, world = HospitalTaskManager(CONFIG.hospital), WorldModel(cabinets_to_visit=[0])
    task.step(world)                          # enters INIT
    world.perceptor_status = Status.STATE_DONE
    task.step(world)                          # INIT -> FIT
    assert world.phase == "FIT"
    world.perceptor_status, world.planner_status = Status.STATE_BUSY, Status.STATE_ERROR
    task.step(world)
    assert world.phase == "FIT_MOVE" and task.fit_turns == 1


def test_relocating_a_blocked_turn_moves_the_robot_and_turns_again():
    # the campaign's one loss (h2019-00374): tracking lost beside a person, the turn of the
    # relocation blocked, the person waiting for the robot: 552 s standing, then the time limit
    task, world = HospitalTaskManager(CONFIG.hospital), WorldModel(cabinets_to_visit=[0])
    task.enter(world, "FOLLOW", "test")
    world.tracking_lost = True
    task.step(world)
    assert world.phase == "RELOCATE"
    world.tracking_lost, world.planner_status = False, Status.STATE_ERROR      # the turn is blocked
    task.step(world)
    assert world.phase == "RELOCATE_MOVE" and world.planner_mode == Mode.PP_MODE_EXPLORE
    world.planner_status = Status.STATE_DONE                                   # at another spot
    task.step(world)
    assert world.phase == "RELOCATE" and world.planner_mode == Mode.PP_MODE_ROTATE
    for _ in range(CONFIG.hospital.max_fit_turns):                              # blocked wherever it goes
        world.planner_status = Status.STATE_ERROR
        task.step(world)
        world.planner_status = Status.STATE_DONE
        task.step(world)
    assert world.phase == "ERROR" and "keeps it from turning" in world.message
