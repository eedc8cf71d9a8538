# Networks. The paper: 3 layers x 256 units, HyperNetwork goal conditioning.
normalize: true             # running observation normalisation (separate for actor and critic)
# Matrix products of every network in bfloat16 (weights, optimiser, normalisers, losses stay float32).
# auto = bfloat16 where the hardware does it natively (AMX / AVX512-BF16 CPUs, recent GPUs), else float32.  [A]
precision: auto             # auto | float32 | bfloat16
actor:
  hidden_units: 256         # [P]
  num_layers: 3             # [P]
  conditioning: hyper       # hyper | none  [P: hyper]
  hyper_units: 32           # [A] hidden units of the HyperNetwork's goal encoder
  hyper_rank: 4             # [A] rank of the goal-generated part of the last layer's weights
  voice_prior: 0.5          # [A] a fresh policy's probability of pressing the voice reminder per decision (0.5: uniform, ML-Agents')
critic:
  hidden_units: 256         # [A] the paper's network size, applied to the critic as ML-Agents does
  num_layers: 3             # [A] as hidden_units
  num_heads: 4              # ML-Agents' residual self-attention
  count_feature: true       # ML-Agents >= 0.28: normalised live-agent count
