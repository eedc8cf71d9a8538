# MA-POCA hyper-parameters: ML-Agents' POCA defaults (mlagents-poca.md 6) unless marked.
# The paper's Table 1 is not in our text; every value here is [A] (the network size is in conf/model/).
gamma: 0.99                 # extrinsic discount
lmbda: 0.95                 # TD(lambda)
learning_rate: 3.0e-4
learning_rate_schedule: linear   # linear | constant (ML-Agents' code default: linear)
clip_epsilon: 0.2
epsilon_schedule: linear
entropy_coeff: 5.0e-3       # ML-Agents' beta
beta_schedule: linear
num_epochs: 3
frames_per_batch: 2048      # env-steps per update (ML-Agents buffer_size 10240 agent-steps / 5 agents)
minibatch_size: 256         # env-steps per minibatch (ML-Agents batch_size 1024 agent-steps / ~4 agents)
value_coeff: 0.5
baseline_coeff: 0.25
max_grad_norm: 0.0          # 0 = no clipping, as ML-Agents
advantage_normalization: mean_std   # mean_std (ML-Agents: subtract the batch mean, divide by the std) | std (divide only: keeps each advantage's sign) | none
critic_warmup_frames: 0     # learner env-steps during which only the critic (and curiosity) learn: for starting from a cloned actor with an untrained critic (0: none, as ML-Agents)
target_kl: 0.0             # once a minibatch's approximate KL from the collecting policy passes 1.5 x this, the actor stops learning for the rest of the iteration (the critic goes on); 0: no limit, as ML-Agents
stagger_episodes: false     # each stage cuts its environments' first episodes short at random steps, so batches hold every moment of the episode rather than the same 3.2 s of each (environments reset together run in lockstep); false: lockstep, as before
time_horizon: 0             # env-steps after which the lambda-returns are cut and bootstrapped from V (ML-Agents' time_horizon, default 64); must divide frames_per_batch / num_envs. 0: that whole length (32 at budget=cpu, 16 at budget=paper)  [A]
