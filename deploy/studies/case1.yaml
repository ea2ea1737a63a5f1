# Case 1 of the paper (section 9.1, Fig. 7): the proposed scheme with and without the NDO and
# the H-infinity term, on the grasp scenario, the optimiser in the loop for every law.
#   build/release/bin/uvms-compose study deploy/studies/case1.yaml --out runs/case1
name: case1
title: "Case 1: with and without the NDO or the H-infinity term"
figures: "Fig. 7"
kind: runs
scenario: ../scenarios/grasp.yaml
seeds: 5                  # scenario seeds 1..5: the signs of the 15 % uncertainty, the optimiser's seeds
paper: >-
  Only NDO + H-infinity together reject the disturbances and converge; the NDO alone leaves a
  small tracking error (its biased estimate), the H-infinity term alone does not converge.
members:
  - name: proposed
    label: "CTC + NDO + H-inf (proposed)"
    set: [controller.law=proposed]
    paper: "convergent tracking, disturbances rejected"
  - name: ctc_ndo
    label: "CTC + NDO (no H-inf)"
    set: [controller.law=ctc_ndo]
    paper: "fails to track: a small remaining error"
  - name: ctc_hinf
    label: "CTC + H-inf (no NDO)"
    set: [controller.law=ctc_hinf]
    paper: "not convergent"
  - name: ctc
    label: "CTC alone"
    set: [controller.law=ctc]
    paper: "not discussed (implied worst)"
