"""Networks: goal-conditioned actor, POCA critic, curiosity (ICM), observation normaliser."""
