# The study issue's plan: the nine experiments of conf/experiment/, three seeds for S3 and S2-2, one
# for the rest (17 runs), each as its experiment config composes it. Listed in the order they run
# (seed-major: a study stopped early still has one seed of every experiment).
#   python benchmarks/paper_study.py                        # this plan, budget=cpu
experiments:
  s3_no_inducement: {seeds: 3}
  s3_inducement: {seeds: 3}
  s2_2_no_inducement: {seeds: 3}
  s2_2_inducement: {seeds: 3}
  s2_1_no_inducement: {seeds: 1}
  s2_1_inducement: {seeds: 1}
  s1_no_inducement: {seeds: 1}
  s1_inducement: {seeds: 1}
  s1_ideal: {seeds: 1}
