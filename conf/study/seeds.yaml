# Three training seeds of the robust_single recipe, each run's checkpoint picked by the
# selection rule (epistrap ship --select's), against the shipped family on the paper grid: the
# research loop of benchmarks/seeds/run_queue.sh + ship --select + family_sweeps.sh as one study.
# ~1 h per seed on 2 cores; interrupt it at will, the rerun resumes.
#   epistrap study seeds --dir outputs/study/seeds
defaults: [schema, _self_]
name: seeds
recipes:
  - name: robust_single_recipe
    overrides: [experiment=robust_single, agent.collector=lean]
    seeds: [0, 1, 2]
    select: rule
shipped: [robust_single@*]
sweeps:
  - name: paper
    overrides: [sweep=paper]
