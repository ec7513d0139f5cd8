"""Every blackboard key of the executive, in one place.

All live under a run's namespace (`/bt_exec/` by default, one of its own per
run of the scenario runner); a behaviour registers the keys it
reads and writes in its constructor (py_trees checks the access).  Values:

- `world` (World): the perceived world state, written by Perceive every tick.
- `user_active` (bool): the user's hand is in view, or the user did
  something within the quiet period (the turn-taking trigger).
- `user_hand_in_view` (bool): the user's hand alone, as perception reports it.
- `user_behaviours` (list[Behaviour]): what the user did in the current
  turn, recognised from poses; cleared once the intention was inferred.
- `user_object` (str | None): the object the user handles (the gaze's Ou).
- `last_user_activity` (float): sim time of the user's last activity.
- `pending_commands` (list[str]): commands from the timeline, not yet sent
  to the memory.
- `verdict` (Verdict | None): the internal simulator's verdict on the next
  behaviour, when executable (Execute reads it).
- `repair_pending` (Verdict | None): a behaviour that cannot run, waiting
  for Repair.
- `repair_failure` (str | None): why the last repair of `repair_pending`
  failed (the planner found none, or the retry limit was reached); Give up
  reports it.
- `executing` (Behaviour | None): the behaviour the arms are doing now.
- `gaze_target` (str | None): what the head looks at: an object, `left
  hand` / `right hand`, `user`, or None (ahead).
- `went_home` (bool): the robot reached its initial state after "no
  executable behaviour" (Give up resets it at each stop; Go home runs
  only while the scheduler is stopped, so a new sequence ends it).
"""

from __future__ import annotations

NAMESPACE = "/bt_exec/"
WORLD = "world"
USER_ACTIVE = "user_active"
USER_HAND_IN_VIEW = "user_hand_in_view"
USER_BEHAVIOURS = "user_behaviours"
USER_OBJECT = "user_object"
LAST_USER_ACTIVITY = "last_user_activity"
PENDING_COMMANDS = "pending_commands"
VERDICT = "verdict"
REPAIR_PENDING = "repair_pending"
REPAIR_FAILURE = "repair_failure"
EXECUTING = "executing"
GAZE_TARGET = "gaze_target"
WENT_HOME = "went_home"

ALL = (WORLD, USER_ACTIVE, USER_HAND_IN_VIEW, USER_BEHAVIOURS, USER_OBJECT, LAST_USER_ACTIVITY, PENDING_COMMANDS,
       VERDICT, REPAIR_PENDING, REPAIR_FAILURE, EXECUTING, GAZE_TARGET, WENT_HOME)
