"""The live MAVLink link (issue 20).

GV telemetry in, setpoints or rolling missions out, a .tlog of everything.
"""
