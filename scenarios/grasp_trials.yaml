# The Afford-X paper's grasping trials: 6 tasks x 5 scenes x 5 random layouts = 150 trials per
# method, here for three methods (Afford-X, the oracle upper bound, the noun-matching
# baseline): 450 trials. Run with `afx sweep scenarios/grasp_trials.yaml --out runs/grasp_trials
# --workers 2`; rerun the same command to resume after a stop. docs/evaluation.md explains it.
#
# Every scene holds at least one object serving each task (the knowledge base's serving
# categories: drink water - mug, paper cup, bottle, glass, cup; spread butter - knife, spoon,
# spatula; protect items from rain - umbrella, plastic bag, shoulder bag, backpack; stream
# video - laptop, phone; clean electronic screens - towel, napkin; stir the chocolate - spoon,
# spatula) among three distractors. A layout is a random seed: it draws every object's
# variant, pose and surface (table or counter) afresh.
base: grasp_trial_room.yaml
axes:
  - name: task
    values:
      - {name: drink water, scenario_text: "{task: {goal: drink water with something}}"}
      - {name: spread butter, scenario_text: "{task: {goal: spread butter with something}}"}
      - {name: protect from rain, scenario_text: "{task: {goal: protect items from rain with something}}"}
      - {name: stream video, scenario_text: "{task: {goal: stream video with something}}"}
      - {name: clean screens, scenario_text: "{task: {goal: clean electronic screens with something}}"}
      - {name: stir chocolate, scenario_text: "{task: {goal: stir the chocolate with something}}"}
  - name: scene
    values:
      - name: scene 1
        scenario_text: |
          sample_objects:
            - {count: 1, categories: [mug], surfaces: [table, counter]}
            - {count: 1, categories: [spoon], surfaces: [table, counter]}
            - {count: 1, categories: [umbrella], surfaces: [table, counter]}
            - {count: 1, categories: [laptop], surfaces: [table, counter]}
            - {count: 1, categories: [towel], surfaces: [table, counter]}
            - {count: 3, categories: [book, box, bowl, remote, candle], surfaces: [table, counter]}
      - name: scene 2
        scenario_text: |
          sample_objects:
            - {count: 1, categories: [paper_cup], surfaces: [table, counter]}
            - {count: 1, categories: [knife], surfaces: [table, counter]}
            - {count: 1, categories: [spatula], surfaces: [table, counter]}
            - {count: 1, categories: [plastic_bag], surfaces: [table, counter]}
            - {count: 1, categories: [phone], surfaces: [table, counter]}
            - {count: 1, categories: [towel], surfaces: [table, counter]}
            - {count: 3, categories: [stapler, tape, vase, plate, sponge], surfaces: [table, counter]}
      - name: scene 3
        scenario_text: |
          sample_objects:
            - {count: 1, categories: [bottle], surfaces: [table, counter]}
            - {count: 1, categories: [spoon], surfaces: [table, counter]}
            - {count: 1, categories: [shoulder_bag], surfaces: [table, counter]}
            - {count: 1, categories: [laptop], surfaces: [table, counter]}
            - {count: 1, categories: [napkin], surfaces: [table, counter]}
            - {count: 3, categories: [book, box, candle, remote, sponge], surfaces: [table, counter]}
      - name: scene 4
        scenario_text: |
          sample_objects:
            - {count: 1, categories: [glass], surfaces: [table, counter]}
            - {count: 1, categories: [knife], surfaces: [table, counter]}
            - {count: 1, categories: [spoon], surfaces: [table, counter]}
            - {count: 1, categories: [umbrella], surfaces: [table, counter]}
            - {count: 1, categories: [phone], surfaces: [table, counter]}
            - {count: 1, categories: [towel], surfaces: [table, counter]}
            - {count: 3, categories: [bowl, plate, stapler, vase, tape], surfaces: [table, counter]}
      - name: scene 5
        scenario_text: |
          sample_objects:
            - {count: 1, categories: [mug], surfaces: [table, counter]}
            - {count: 1, categories: [spatula], surfaces: [table, counter]}
            - {count: 1, categories: [plastic_bag], surfaces: [table, counter]}
            - {count: 1, categories: [laptop], surfaces: [table, counter]}
            - {count: 1, categories: [napkin], surfaces: [table, counter]}
            - {count: 3, categories: [book, box, bowl, candle, sponge], surfaces: [table, counter]}
  - name: layout
    values:
      - {name: "1", scenario_text: "{random_seed: 1}"}
      - {name: "2", scenario_text: "{random_seed: 2}"}
      - {name: "3", scenario_text: "{random_seed: 3}"}
      - {name: "4", scenario_text: "{random_seed: 4}"}
      - {name: "5", scenario_text: "{random_seed: 5}"}
  - name: method
    values:
      - {name: affordx, scenario_text: "{perception: !AffordXPerception {}}"}
      - {name: oracle, scenario_text: "{perception: !OraclePerception {}}"}
      - {name: noun, scenario_text: "{perception: !NounPerception {}}"}
