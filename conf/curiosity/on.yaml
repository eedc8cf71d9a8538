# Curiosity (ICM) as ML-Agents' reward provider (mlagents-poca.md 7).
enabled: true
strength: 0.02              # [A] the paper sets 0.06 for S3 only (s3 experiments override this)
# Every number below is ML-Agents' curiosity default (the paper gives only the strength)  [A]
gamma: 0.99
hidden_units: 128
num_layers: 2
model_units: 256
forward_weight: 0.2
loss_multiplier: 10.0
learning_rate_schedule: follow   # [A] follow: the ICM learns at the policy's scheduled rate (algo.learning_rate_schedule) | constant: at algo.learning_rate throughout, as ML-Agents' curiosity provider
conditioning: none          # [A] none: plain encoder layers | hyper: the encoder's last layer generated from the goal (the actor's low-rank HyperNetwork, model.actor.hyper_units / hyper_rank), as ML-Agents' NetworkBody with goal-signal observations
