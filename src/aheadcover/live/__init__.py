"""Live operation, the ground vehicle's side (issue 19): how the GV moves and where it is.

* :mod:`aheadcover.live.profiles` — the GV's progress ``s(t)`` along a known route
  (:class:`~aheadcover.live.profiles.GVMotion`) and the synthetic speed profiles of issue 19
  (:func:`~aheadcover.live.profiles.parse_profile`: ``constant``, ``sine``, ``stop-and-go``,
  ``stop``, ``surge``);
* :mod:`aheadcover.live.track` — timestamped GV fixes (:class:`~aheadcover.live.track.Fixes`),
  synthesised along a route with seeded GPS noise and dropped fixes, or read from a CSV or GPX
  track;
* :mod:`aheadcover.live.matching` — the map matcher
  (:class:`~aheadcover.live.matching.RouteMatcher`): fed one fix at a time, it reports the GV's
  progress along the route (filtered, never backwards, never faster than the GV's speed bound),
  its lateral offset, whether it is off the route, and its speed.

The planner side of live operation (a receding-horizon session and the replay command) is
built on top of these modules and is not part of them.
"""
