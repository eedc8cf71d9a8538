"""Learning rules: the POCA advantage (lambda-returns, counterfactual baseline, posthumous
credit), `POCALoss`, and schedules."""
