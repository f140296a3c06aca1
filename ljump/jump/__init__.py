"""The long-jump problems: thrust and landing steps as named-term NLPs, the staged pipeline,
re-simulation checks, the JumpPlan and the reports (paper Section III)."""
