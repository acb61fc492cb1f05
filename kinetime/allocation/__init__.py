"""Step 7 and the time allocation of each district: the paper's normal curve searched
(:mod:`.search`) and the jerk-optimal smooth shape (:mod:`.optimal`)."""
