# Where the numbers in results/ come from: the command, the machine and the date of each
# input of `shepherd report --from-results results` (analysis/figures/report_results.py names
# the inputs). The date is that of the commit that added the numbers (git log -- PATH).
# machine: every input below was computed on the project's machine, a 2-core AMD EPYC
# (x86-64, AVX-512; KVM guest), unless its entry says otherwise.
machine: 2-core AMD EPYC (x86-64, AVX-512)
inputs:
  evolution_30runs:
    command: scripts/shepherd evolve --runs 30 --generations 10 --trials 4 --popsize 10 --sensor 4 --seed 2023 --post-trials 100 --out runs/evolution_30runs --cluster local
    date: 2026-12-16
    note: 30 runs at 0.5 % of the paper's budget (docs/FIDELITY.md)
  evolution_default4:
    command: scripts/shepherd evolve --runs 1 --generations 80 --trials 50 --sensor 4 --seed 2022 --out runs/default4
    date: 2026-12-13
  evolution_extended6:
    command: scripts/shepherd evolve --runs 1 --generations 50 --trials 50 --sensor 6 --seed 2023 --out runs/extended6
    date: 2026-12-13
  evolution_paper4:
    command: scripts/shepherd evolve --runs 1 --generations 80 --trials 50 --sensor 4 --seed 2021 --set sheep_shepherd_range=.inf --set sheep_fear_overrides=false --out runs/paper4
    date: 2026-12-13
    note: the m3 model (docs/FIDELITY.md)
  engines:
    command: scripts/shepherd figure engines
    date: 2026-12-20
    note: the cross-engine study (fast, pymunk, Enki); cells computed on 2026-12-19 and 2026-12-20, cached in results/figures/engines/data (docs/FIDELITY.md, "The paper's simulator")
  fig3:
    command: scripts/shepherd figure 3 --out results/figures/fig3
    date: 2026-12-19
  fig4:
    command: scripts/shepherd figure 4 --out results/figures/fig4
    date: 2026-12-19
  fig5:
    command: scripts/shepherd figure 5 --out results/figures
    date: 2026-12-13
    note: engine version 1 (docs/FIDELITY.md)
  fig6:
    command: scripts/shepherd figure 6 --trials 100 --out runs/fig6_100 --cluster local
    date: 2026-12-16
  fig7a:
    command: scripts/shepherd figure 7 --sensor 4 --out runs/fig7a
    date: 2026-12-13
  fig7b:
    command: scripts/shepherd figure 7 --sensor 6 --out runs/fig7b100
    date: 2026-12-16
  fig8:
    command: scripts/shepherd figure 8 --out results/figures/fig8
    date: 2026-12-19
  dynamic_goal:
    command: scripts/shepherd figure dynamic_goal --out results/figures/dynamic_goal
    date: 2026-12-19
  baselines:
    command: scripts/shepherd figure baselines --out results/baselines --cache figures/out/data
    date: 2026-12-18
  m3:
    title: "The m3 model: Fig. 5 and the m = 10 row of Fig. 7a (docs/FIDELITY.md)"
    command: scripts/shepherd figure 5 --out results/figures/m3 --set sheep_shepherd_range=.inf --set sheep_fear_overrides=false
    date: 2026-12-13
    note: run when m3 was the default model (the --set options give that model today); engine version 1
  scaling_mechanism:
    command: scripts/shepherd figure scaling_mechanism --out results/figures/scaling_mechanism --cache runs/trace_cache
    date: 2026-12-19
  noise_deadline:
    command: scripts/shepherd figure noise_deadline --out results/figures/noise_deadline --cache runs/trace_cache
    date: 2026-12-19
