# Behavioural cloning from a scripted demonstrator, as ML-Agents' `behavioral_cloning`; off: the
# paper trained without demonstrations. `imitation=s3_scripted` turns it on for S3.
enabled: false
demonstrator: s3_scripted   # a name in inducenav.evaluation.scripted.DEMONSTRATORS
episodes: 16                # demonstration episodes recorded on the set spawn before training
noise: 0.0                  # chance per agent-step that a random motion is executed (the sample keeps the demonstrator's choice)
strength: 0.5               # weight of the imitation loss
steps: 0                    # env-steps over which the strength falls linearly to 0 (0: constant)
batch_size: 256             # demonstration agent-steps per minibatch
min_success: 0.9            # refuse demonstrations whose own episodes converge less often than this
options: {}                 # the demonstrator's geometry (each demonstrator's file lists its own)
