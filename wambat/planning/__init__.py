"""The batting planner (Sections 4-7 and Algorithm 1 of the paper) will live here.

It will hold the feasible poses of Section 4 (contact boundaries of the three objects, IK
candidates), the feasible arm states of Sections 5-6 (the sixteen constraints on
ξ = (φ1, φ2, ω1, ω2), the paper's search and the whole region Ξ), and the per-frame replanning
cycle `Planner.plan(estimate, arm_state, t0) -> Plan | NoPlan` of Section 7.
"""
