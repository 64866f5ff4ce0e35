"""The sensor planner of chapters 4-5: requests, tokens and grants, task control,
bus-driver timing, progress watch, preemption and the event log."""
