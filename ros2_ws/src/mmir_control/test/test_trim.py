"""The curvature trim on scripted paths: kappa = a (theta - theta_0), no ROS."""

import math

import pytest

from mmir_control.trim import CurvatureTrim

THETA_0 = math.radians(-2.0)  # the command at which this robot crawls straight
SLOPE = 20.0  # curvature per radian of command beyond it (1/m)


def drive(trim, commands, step_m=0.002, start=(0.0, 0.0), servo_lag=None):
    """Feed samples of a robot following kappa = SLOPE (theta - THETA_0), per (metres, theta).

    Returns the distance and heading at the end. servo_lag: the servo's reading trails the
    command by this many samples (it swings the module while it moves).
    """
    distance, heading = start
    history = []
    for metres, theta in commands:
        for _ in range(round(metres / step_m)):
            distance += step_m
            heading += SLOPE * (theta - THETA_0) * step_m
            history.append(theta)
            servo = history[-1 - servo_lag] if servo_lag and len(history) > servo_lag else theta
            trim.add(distance, heading, theta, servo)
    return distance, heading


def test_a_straight_crawl_at_the_offset_gives_the_offset():
    trim = CurvatureTrim()
    drive(trim, [(0.5, THETA_0)])
    assert trim.trim_rad == pytest.approx(THETA_0, abs=math.radians(0.15))
    assert trim.points >= 10


def test_driving_off_straight_still_finds_the_angle_of_a_straight_path():
    # Commands that all curve: the line through them is extrapolated to zero curvature.
    trim = CurvatureTrim()
    drive(trim, [(0.3, math.radians(3.0)), (0.3, math.radians(-5.0)), (0.3, math.radians(1.0))])
    assert trim.trim_rad == pytest.approx(THETA_0, abs=math.radians(0.3))


def test_no_wind_up_after_a_turn():
    # A turn, then the heading error decaying towards the new setpoint as a proportional
    # controller steers it: the trim stays where a straight crawl put it.
    trim = CurvatureTrim()
    state = drive(trim, [(0.4, THETA_0)])
    learned = trim.trim_rad
    state = drive(trim, [(0.15, math.radians(28.0))], start=state)
    error = 0.1
    for _ in range(40):  # 1 cm at a time
        state = drive(trim, [(0.01, learned + 0.8 * error)], start=state)
        error -= SLOPE * 0.8 * error * 0.01
    assert abs(trim.trim_rad - THETA_0) < math.radians(0.2)


def test_a_moving_servo_starts_the_window_again():
    trim = CurvatureTrim()
    commands = [(0.01, math.radians(20.0 if k % 2 else -20.0)) for k in range(40)]
    drive(trim, commands, servo_lag=3)
    assert trim.points == 0 and trim.trim_rad == 0.0


def test_the_first_window_after_the_servo_moved_is_left_out():
    trim = CurvatureTrim(window_m=0.03)
    state = drive(trim, [(0.0, THETA_0), (0.002, math.radians(10.0))])  # a window starts
    state = drive(trim, [(0.045, THETA_0)], start=state)  # the servo moved: 1.5 windows
    assert trim.points == 0
    drive(trim, [(0.02, THETA_0)], start=state)  # the second window completes
    assert trim.points == 1


def test_tight_turns_do_not_bend_the_line():
    # Circles at a radius of 10 cm curve less than the line through straight crawling says:
    # they are left out, and a long circle does not move the trim.
    trim = CurvatureTrim()
    state = drive(trim, [(0.3, THETA_0)])
    learned = trim.trim_rad
    points = trim.points
    distance, heading = state
    for _ in range(200):  # 2 m of a 0.1 m radius circle at 0.5 rad
        distance += 0.01
        heading += 0.1
        trim.add(distance, heading, 0.5, 0.5)
    assert trim.points == points and trim.trim_rad == learned
