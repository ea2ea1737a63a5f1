# Case 2 of the paper (section 9.2, Fig. 8): every optimiser on the same snapshots of the grasp
# run, equal evaluation budgets, cost and time against `reference` (the best attainable value of
# the same evaluation function, always run). One `uvms-optimizer compare`; seeds = repeats.
# This file: the paper as printed (unit weights, the 84-number direct search); case2.yaml is the
# working formulation (default weights, structured search).
#   build/release/bin/uvms-compose study deploy/studies/case2-literal.yaml --out runs/case2-literal
name: case2-literal
title: "Case 2, as printed: unit weights (C1 = I, D12 = I), the direct 84-number search"
figures: "Fig. 8"
kind: compare
scenario: ../scenarios/grasp.yaml
seeds: 5                  # repeats per algorithm and snapshot (different optimiser seeds)
set: [hinf.weights=unit, optimizer.parametrization=direct]
paper: >-
  GWO reaches a better optimum than PSO, ACO, GA and Kleinman, in less than 100 ms per solve;
  PSO, ACO and GA take longer, Kleinman cannot work efficiently online.
members:
  - name: wolf_pack
    label: "wolf pack (paper's GWO; Table 4 with n, T_max / 10)"
    paper: "best optimum, < 100 ms"
  - name: gwo
    label: "GWO (Mirjalili, pagmo)"
    paper: "(the paper's GWO is the wolf pack above)"
  - name: pso
    label: "PSO (pagmo)"
    paper: "worse optimum, slower than GWO"
  - name: ga
    label: "GA (pagmo sga)"
    paper: "worse optimum, slower than GWO"
  - name: aco
    label: "ACO (pagmo gaco)"
    paper: "worse optimum, slower than GWO"
  - name: kleinman
    label: "Kleinman (Riccati iteration)"
    paper: "cannot work efficiently online"
