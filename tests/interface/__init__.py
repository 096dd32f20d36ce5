"""Tests of the interface type system (SPEC §2.1 to §2.3)."""
