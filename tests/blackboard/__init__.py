"""Tests of the local blackboard (SPEC §3 to §5)."""
