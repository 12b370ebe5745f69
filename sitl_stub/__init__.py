"""A PX4-style MAVLink SITL simulator of N vehicles in one process (docs/design.md §2; docs/stub.md).

Modules, each with one job:

- ``server``     the process: vehicles, links, the fixed-step sim loop (``Stub``, ``StubConfig``)
- ``vehicle``    one vehicle's flight modes, landed states, battery failsafes (pure)
- ``kinematics`` the point-mass motion limits (pure)
- ``battery``    the thesis §4.4 battery faker on the shared energy model (pure)
- ``params``     the parameter table (PX4 names + SIM_*)
- ``autopilot``  one vehicle's MAVLink side: message handlers, streams, fault settings
- ``commands``   COMMAND_LONG/INT → vehicle, with PX4's results
- ``command_target`` what a command handler may touch of the autopilot (a Protocol)
- ``telemetry``  the streamed messages, built from a vehicle
- ``streams``    per-link message intervals
- ``link``       one UDP link: partner locking, signing (``acw.link.signing``), fault injection
- ``control``    the client side of run-time control (``set_param``, ``ParamClient``)
- ``journal``, ``console``  the JSON-lines journal (``acw.journal``) and the readable state table
- ``cli``        ``acw sitl`` and ``acw sitl-ctl``
"""
