"""The robot: a PyBullet world built from the world state, a two-armed
mobile robot (two Franka Pandas on a base with a torso and a pan-tilt head),
OMPL arm planning behind closure factories, behaviour execution, perception
through the head camera and a simulated user whose behaviours the robot
recognises from poses.  Start at `robot.controller.RobotController`."""
