"""viewer.panels.player: the Playback folder follows the clock, and nothing plays before a plan."""

from __future__ import annotations

from viewer.geometry.trajectory import Trajectory
from viewer.panels.player import Player


def test_nothing_plays_before_a_plan(viser_server):
    player = Player(viser_server.gui, pose=lambda t: None)
    player.toggle()
    assert not player.playback.playing and player.play_button.label == "Play"
    assert player.time_slider.disabled


def test_a_plan_plays_from_its_start_and_pauses(viser_server, plan):
    posed: list[float] = []
    player = Player(viser_server.gui, pose=posed.append)
    trajectory = Trajectory.from_plan(plan)
    start_s = player.load(trajectory)
    assert start_s == float(trajectory.t_s[0])
    assert player.playback.playing and player.play_button.label == "Pause"
    assert player.time_slider.max == round(float(trajectory.t_s[-1]), 2)
    assert not player.time_slider.disabled
    player.toggle()
    assert not player.playback.playing and player.play_button.label == "Play"


def test_the_clock_poses_the_vehicle_while_playing(viser_server, plan):
    import threading

    posed = threading.Event()
    player = Player(viser_server.gui, pose=lambda t: posed.set())
    player.load(Trajectory.from_plan(plan))
    player.start()
    try:
        assert posed.wait(timeout=5.0)
    finally:
        player.close()


def test_the_plots_follow_the_clock_a_few_times_a_second_and_where_it_stops(viser_server, plan):
    import threading
    import time

    from viewer.panels.player import FOLLOW_PERIOD_S

    followed: list[float] = []
    caught_up = threading.Event()

    def follow(t_s: float) -> None:
        followed.append(t_s)
        if not player.playback.playing and t_s == player.playback.time_s:
            caught_up.set()

    player = Player(viser_server.gui, pose=lambda t: None, follow=follow)
    player.load(Trajectory.from_plan(plan))
    player.start()
    try:
        time.sleep(1.0)
        assert 2 <= len(followed) <= 1.0 / FOLLOW_PERIOD_S + 1, "a few times a second, not 30"
        assert followed == sorted(followed)
        player.toggle()  # pause, then scrub: the line goes where the operator put it
        player.playback.scrub(1.5)
        assert caught_up.wait(timeout=2.0)
        count = len(followed)
        time.sleep(3 * FOLLOW_PERIOD_S)
        assert len(followed) == count, "nothing more while the time stands"
    finally:
        player.close()
