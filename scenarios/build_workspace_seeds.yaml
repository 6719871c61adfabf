# The executor's target protocol (docs/executor.md): the main demo, "build up a space for
# working", over 20 random layouts (seeds 0-19: every serving object's variant, pose and surface
# drawn afresh), physics grasping, with the oracle upper bound and with Afford-X. Each trial is
# one whole episode of five sub-tasks; the report's per-task table gives each sub-task's
# success rate over the seeds. Run with
#   afx sweep scenarios/build_workspace_seeds.yaml --out runs/build_workspace_seeds --workers 2
# (`--only method=oracle` for the oracle alone); rerun the same command to resume.
base: build_workspace.yaml
# No replay per trial (3-5 MB each); the room camera's snapshots stay.
scenario_text: "{output: {replay: false}}"
axes:
  - name: seed
    values:
      - {name: "0", scenario_text: "{random_seed: 0}"}
      - {name: "1", scenario_text: "{random_seed: 1}"}
      - {name: "2", scenario_text: "{random_seed: 2}"}
      - {name: "3", scenario_text: "{random_seed: 3}"}
      - {name: "4", scenario_text: "{random_seed: 4}"}
      - {name: "5", scenario_text: "{random_seed: 5}"}
      - {name: "6", scenario_text: "{random_seed: 6}"}
      - {name: "7", scenario_text: "{random_seed: 7}"}
      - {name: "8", scenario_text: "{random_seed: 8}"}
      - {name: "9", scenario_text: "{random_seed: 9}"}
      - {name: "10", scenario_text: "{random_seed: 10}"}
      - {name: "11", scenario_text: "{random_seed: 11}"}
      - {name: "12", scenario_text: "{random_seed: 12}"}
      - {name: "13", scenario_text: "{random_seed: 13}"}
      - {name: "14", scenario_text: "{random_seed: 14}"}
      - {name: "15", scenario_text: "{random_seed: 15}"}
      - {name: "16", scenario_text: "{random_seed: 16}"}
      - {name: "17", scenario_text: "{random_seed: 17}"}
      - {name: "18", scenario_text: "{random_seed: 18}"}
      - {name: "19", scenario_text: "{random_seed: 19}"}
  - name: method
    values:
      - {name: oracle, scenario_text: "{perception: !OraclePerception {}}"}
      - {name: affordx, scenario_text: "{perception: !AffordXPerception {}}"}
