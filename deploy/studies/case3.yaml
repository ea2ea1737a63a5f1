# Case 3 of the paper (section 9.3, Figs. 10-14): the proposed scheme against SMC, PID and the
# conventional Kleinman H-infinity controller on the grasp scenario. The optimiser runs only for
# `proposed` (the other three run on fixed gains). Figs. 12-14 are the proposed run's own plots.
#   build/release/bin/uvms-compose study deploy/studies/case3.yaml --out runs/case3
name: case3
title: "Case 3: the proposed scheme against SMC, PID and Kleinman H-infinity"
figures: "Figs. 10, 11 (and 12-14 for proposed)"
kind: runs
scenario: ../scenarios/grasp.yaml
seeds: 5
detail_member: proposed   # its velocity, acceleration and force plots are Figs. 12-14
paper: >-
  Only the proposed scheme meets rapid response, tracking accuracy and disturbance attenuation;
  its forces and torques stay within eq. 39.
members:
  - name: proposed
    label: "proposed (CTC + NDO + H-inf, wolf pack)"
    set: [controller.law=proposed]
    paper: "the only one meeting the requirements; forces within (39)"
  - name: smc
    label: "SMC"
    set: [controller.law=smc, optimizer.instances=0]
    paper: "less accurate, less robust"
  - name: pid
    label: "PID"
    set: [controller.law=pid, optimizer.instances=0]
    paper: "less accurate, less robust"
  - name: hinf_kleinman
    label: "H-inf (Kleinman)"
    set: [controller.law=hinf_kleinman, optimizer.instances=0]
    paper: "less accurate, less robust"
