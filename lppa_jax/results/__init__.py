"""What a finished sweep becomes: its summary, the compact evidence, the verdicts on the thesis's claims,
the figures and the report, and the contrasts between sweeps.  Nothing here runs a learner."""
