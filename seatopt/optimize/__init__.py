"""Optimisers: the lockstep integer GA (and its pymoo engine), with restarts and polish."""
