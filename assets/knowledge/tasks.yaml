# Affordance knowledge base: verb-pronoun tasks and the object categories that serve them,
# most preferred first (rank 1). Format and splits: docs/knowledge.md. Check with
# `afx kb validate`; the splits are recomputed from splits.seed by `afx kb split`.
format_version: 1
splits:
  seed: 0
  unseen_task_fraction: 0.2
  held_out_category_fraction: 0.15
  always_seen:
  - drink water with something
  - spread butter with something
  - protect items from rain with something
  - stream video with something
  - clean electronic screens with something
  - stir the chocolate with something
  - write notes with something
  - light up the desk with something
  - type with something
  - hold pens with something
  - cut paper with something
  - read a story with something
  - sit comfortably with something
  - carry books with something
  - pour tea with something
  - boil water with something
  - eat soup with something
  - serve food with something
  - cut vegetables with something
  - wipe the table with something
  - clean the dishes with something
  - brush teeth with something
  - store snacks with something
  - carry things with something
  - decorate the table with something
  - watch a movie with something
  - make a call with something
  - measure a line with something
  - staple papers with something
  - tape a box with something
  - hang a picture with something
  - tighten a screw with something
  - dry hands with something
  held_out_categories: [cup, kettle, fork, mouse, hammer, tray, cutting_board]
tasks:
- task: drink water with something
  categories: [mug, paper_cup, bottle, glass, cup]
  split: seen
- task: spread butter with something
  categories: [knife, spoon, spatula]
  split: seen
- task: protect items from rain with something
  categories: [umbrella, plastic_bag, shoulder_bag, backpack]
  split: seen
- task: stream video with something
  categories: [laptop, phone]
  split: seen
- task: clean electronic screens with something
  categories: [towel, napkin]
  split: seen
- task: stir the chocolate with something
  categories: [spoon, spatula]
  split: seen
- task: drink coffee with something
  categories: [mug, cup, paper_cup, glass]
  split: unseen
- task: drink tea with something
  categories: [cup, mug, paper_cup, glass]
  split: seen
- task: drink juice with something
  categories: [glass, cup, paper_cup, bottle, mug]
  split: seen
- task: drink milk with something
  categories: [glass, mug, cup, bottle]
  split: unseen
- task: drink wine with something
  categories: [glass, cup]
  split: seen
- task: sip hot cocoa with something
  categories: [mug, cup, paper_cup]
  split: seen
- task: carry water on a hike with something
  categories: [bottle]
  split: unseen
- task: take a pill with something
  categories: [glass, cup, mug, bottle, paper_cup]
  split: unseen
- task: rinse your mouth with something
  categories: [cup, glass, paper_cup, mug]
  split: seen
- task: give a child a drink with something
  categories: [cup, paper_cup, glass, bottle]
  split: seen
- task: keep water by the bed with something
  categories: [glass, bottle, cup, mug]
  split: seen
- task: carry coffee to the office with something
  categories: [paper_cup, mug, bottle]
  split: seen
- task: keep tea hot on the go with something
  categories: [bottle, mug, paper_cup]
  split: unseen
- task: warm your hands with something
  categories: [mug, cup, paper_cup]
  split: unseen
- task: scoop water from a stream with something
  categories: [cup, mug, bowl, pot]
  split: seen
- task: pour tea with something
  categories: [kettle, pitcher, pot, mug]
  split: seen
- task: pour juice with something
  categories: [pitcher, bottle, cup]
  split: seen
- task: pour milk into cereal with something
  categories: [pitcher, bottle, cup, glass]
  split: seen
- task: serve lemonade with something
  categories: [pitcher, glass, cup, paper_cup]
  split: seen
- task: serve water at a meeting with something
  categories: [pitcher, glass, paper_cup, bottle]
  split: seen
- task: pour water into glasses with something
  categories: [pitcher, bottle, kettle]
  split: seen
- task: serve wine with something
  categories: [glass, bottle, pitcher, cup]
  split: seen
- task: serve coffee to guests with something
  categories: [cup, mug, paper_cup, tray]
  split: unseen
- task: serve drinks to guests with something
  categories: [tray, pitcher, glass, cup]
  split: unseen
- task: hand out drinks with something
  categories: [tray]
  split: seen
- task: carry cups of coffee with something
  categories: [tray, box]
  split: unseen
- task: pour sugar with something
  categories: [spoon, cup, paper_cup, bowl]
  split: seen
- task: boil water with something
  categories: [kettle, pot, pan]
  split: seen
- task: make a cup of tea with something
  categories: [kettle, mug, cup, pot]
  split: unseen
- task: warm milk with something
  categories: [pot, pan, kettle, mug]
  split: seen
- task: heat soup with something
  categories: [pot, pan]
  split: seen
- task: cook pasta with something
  categories: [pot, pan]
  split: seen
- task: fry an egg with something
  categories: [pan, pot]
  split: seen
- task: make popcorn with something
  categories: [pot, pan]
  split: seen
- task: steam vegetables with something
  categories: [pot, pan]
  split: seen
- task: simmer a sauce with something
  categories: [pot, pan]
  split: unseen
- task: melt butter with something
  categories: [pan, pot, bowl]
  split: seen
- task: melt chocolate with something
  categories: [pot, bowl, pan]
  split: unseen
- task: make soup with something
  categories: [pot, pan]
  split: seen
- task: roast vegetables with something
  categories: [pan, tray]
  split: unseen
- task: grill a sandwich with something
  categories: [pan]
  split: seen
- task: bake a cake with something
  categories: [pan, bowl]
  split: seen
- task: reheat leftovers with something
  categories: [pan, pot, bowl, plate]
  split: seen
- task: cook over a campfire with something
  categories: [pot, pan, kettle]
  split: seen
- task: soak beans with something
  categories: [bowl, pot]
  split: seen
- task: marinate meat with something
  categories: [bowl, plastic_bag]
  split: seen
- task: rinse rice with something
  categories: [bowl, pot]
  split: seen
- task: wash vegetables with something
  categories: [bowl, pot, basket, brush]
  split: seen
- task: mix batter with something
  categories: [bowl, spoon, spatula, fork, pot]
  split: seen
- task: whisk eggs with something
  categories: [fork, bowl, spoon]
  split: seen
- task: crack an egg with something
  categories: [knife, spoon, fork, bowl]
  split: seen
- task: separate an egg yolk with something
  categories: [spoon, bowl]
  split: unseen
- task: mash potatoes with something
  categories: [fork, spoon]
  split: seen
- task: toss a salad with something
  categories: [bowl, fork, spoon]
  split: seen
- task: scramble eggs with something
  categories: [pan, spatula, fork]
  split: seen
- task: flip a pancake with something
  categories: [spatula, fork]
  split: seen
- task: flip a burger with something
  categories: [spatula, fork]
  split: unseen
- task: turn a frying fish with something
  categories: [spatula, fork]
  split: seen
- task: stir the soup with something
  categories: [spoon, spatula, fork]
  split: unseen
- task: stir coffee with something
  categories: [spoon, fork]
  split: seen
- task: skim foam off a broth with something
  categories: [spoon, spatula]
  split: seen
- task: taste the sauce with something
  categories: [spoon, fork]
  split: seen
- task: baste a roast chicken with something
  categories: [spoon, brush]
  split: seen
- task: grease a baking pan with something
  categories: [brush, napkin]
  split: unseen
- task: glaze a pastry with something
  categories: [brush, spoon]
  split: seen
- task: frost a cake with something
  categories: [spatula, knife, spoon]
  split: seen
- task: decorate a birthday cake with something
  categories: [candle, spatula, knife]
  split: seen
- task: level a cup of flour with something
  categories: [knife, spatula, ruler]
  split: seen
- task: scoop flour with something
  categories: [cup, spoon, mug, bowl]
  split: seen
- task: measure ingredients with something
  categories: [cup, spoon, mug, glass]
  split: seen
- task: measure cough syrup with something
  categories: [spoon, cup, paper_cup]
  split: seen
- task: scrape the pan with something
  categories: [spatula, spoon, sponge, brush]
  split: seen
- task: lift cookies off a baking sheet with something
  categories: [spatula, knife, fork]
  split: seen
- task: roll out dough with something
  categories: [bottle, glass]
  split: seen
- task: cut cookie shapes with something
  categories: [glass, cup, paper_cup, knife]
  split: seen
- task: get potatoes out of the fire with something
  categories: [spatula, fork]
  split: seen
- task: get a lemon slice out of tea with something
  categories: [spoon, fork]
  split: seen
- task: take a hot pan off the stove with something
  categories: [towel, napkin]
  split: unseen
- task: lift a hot lid with something
  categories: [towel, napkin]
  split: seen
- task: hold a hot dish with something
  categories: [towel, napkin, tray]
  split: seen
- task: open a stuck jar with something
  categories: [towel, spoon, knife]
  split: seen
- task: open a bottle of beer with something
  categories: [spoon, knife, screwdriver]
  split: unseen
- task: smother a small pan fire with something
  categories: [pan, pot, towel]
  split: seen
- task: cut vegetables with something
  categories: [knife, cutting_board, scissors]
  split: seen
- task: chop onions with something
  categories: [knife, cutting_board]
  split: unseen
- task: slice bread with something
  categories: [knife, cutting_board]
  split: seen
- task: peel an apple with something
  categories: [knife]
  split: seen
- task: cut a pizza with something
  categories: [knife, scissors, spatula]
  split: seen
- task: chop herbs with something
  categories: [knife, scissors, cutting_board]
  split: seen
- task: slice cheese with something
  categories: [knife, cutting_board]
  split: seen
- task: carve a roast with something
  categories: [knife, fork, cutting_board]
  split: seen
- task: prepare a sandwich with something
  categories: [knife, cutting_board, plate]
  split: seen
- task: crush garlic with something
  categories: [knife, spoon]
  split: seen
- task: break a chocolate bar with something
  categories: [knife, hammer]
  split: seen
- task: spread jam on toast with something
  categories: [knife, spoon, spatula]
  split: unseen
- task: smear butter on bread with something
  categories: [knife, spoon, spatula]
  split: seen
- task: cut a steak with something
  categories: [knife, fork]
  split: seen
- task: eat soup with something
  categories: [spoon, bowl, mug, cup]
  split: seen
- task: eat cereal with something
  categories: [spoon, bowl, cup, mug]
  split: seen
- task: eat rice with something
  categories: [spoon, fork, bowl, plate]
  split: seen
- task: eat salad with something
  categories: [fork, bowl, plate, spoon]
  split: seen
- task: eat noodles with something
  categories: [fork, bowl, spoon]
  split: seen
- task: eat cake with something
  categories: [fork, plate, spoon]
  split: seen
- task: eat a steak with something
  categories: [knife, fork, plate]
  split: seen
- task: eat ice cream with something
  categories: [spoon, bowl, cup, paper_cup]
  split: unseen
- task: eat yogurt with something
  categories: [spoon, bowl, cup]
  split: seen
- task: feed a baby with something
  categories: [spoon, bottle, bowl, cup]
  split: seen
- task: eat dinner on the sofa with something
  categories: [tray, plate, bowl]
  split: unseen
- task: hold a sandwich with something
  categories: [plate, napkin]
  split: seen
- task: catch crumbs with something
  categories: [plate, napkin, tray]
  split: seen
- task: keep crumbs off your lap with something
  categories: [napkin, towel, tray]
  split: seen
- task: set a place at the table with something
  categories: [plate, fork, knife, spoon, napkin, glass]
  ranks: [1, 2, 2, 2, 3, 3]
  split: seen
- task: serve food with something
  categories: [plate, tray, bowl, pan, pot]
  split: seen
- task: serve soup with something
  categories: [bowl, pot, mug, spoon]
  split: seen
- task: serve salad with something
  categories: [bowl, plate, fork, spoon]
  split: seen
- task: serve a cake with something
  categories: [plate, tray, knife, spatula]
  split: seen
- task: serve a pie with something
  categories: [spatula, knife, plate]
  split: unseen
- task: serve pasta with something
  categories: [bowl, plate, fork, spoon]
  split: seen
- task: serve cheese with something
  categories: [cutting_board, plate, tray]
  split: seen
- task: serve bread with something
  categories: [basket, plate, cutting_board, tray]
  split: unseen
- task: serve chips at a party with something
  categories: [bowl, plate, basket, tray]
  split: seen
- task: pass around candy with something
  categories: [bowl, basket, tray, plate]
  split: seen
- task: offer cookies to guests with something
  categories: [plate, tray, bowl, basket]
  split: seen
- task: serve breakfast in bed with something
  categories: [tray, plate]
  split: unseen
- task: carry dishes to the table with something
  categories: [tray, basket, box]
  split: seen
- task: cool a pie with something
  categories: [tray, plate, cutting_board]
  split: seen
- task: cover a bowl of food with something
  categories: [plate, towel, napkin, plastic_bag]
  split: seen
- task: cover food at a picnic with something
  categories: [napkin, plate, towel, plastic_bag, bowl]
  split: seen
- task: protect the table from a hot pot with something
  categories: [cutting_board, towel, tray, book]
  split: seen
- task: protect the table from a wet glass with something
  categories: [napkin, plate, tray]
  split: seen
- task: store snacks with something
  categories: [box, basket, plastic_bag, bowl, backpack]
  noun_template: store snacks in {object}
  split: seen
- task: store cookies with something
  categories: [box, plastic_bag, basket, bowl]
  split: seen
- task: keep bread fresh with something
  categories: [plastic_bag, box, basket]
  split: seen
- task: keep leftovers with something
  categories: [bowl, box, plate, plastic_bag, pot]
  split: seen
- task: hold fruit with something
  categories: [bowl, basket, plate, tray]
  split: seen
- task: display fruit with something
  categories: [bowl, basket, plate, tray]
  split: unseen
- task: wrap sandwiches with something
  categories: [plastic_bag, box, napkin]
  split: seen
- task: pack a lunch with something
  categories: [box, plastic_bag, backpack]
  split: seen
- task: bring lunch to work with something
  categories: [box, backpack, plastic_bag, shoulder_bag]
  split: seen
- task: store pet food with something
  categories: [box, plastic_bag, basket]
  split: seen
- task: carry books with something
  categories: [backpack, shoulder_bag, box, basket, plastic_bag]
  split: seen
- task: carry things with something
  categories: [basket, box, backpack, shoulder_bag, plastic_bag, tray]
  split: seen
- task: carry groceries with something
  categories: [plastic_bag, basket, shoulder_bag, backpack, box]
  noun_template: carry groceries in {object}
  split: seen
- task: carry a laptop with something
  categories: [backpack, shoulder_bag]
  split: seen
- task: carry school supplies with something
  categories: [backpack, shoulder_bag, box]
  split: unseen
- task: pack for a trip with something
  categories: [backpack, shoulder_bag, box, plastic_bag]
  split: seen
- task: carry personal belongings with something
  categories: [shoulder_bag, backpack, plastic_bag]
  split: seen
- task: carry laundry with something
  categories: [basket, plastic_bag, box, backpack]
  split: unseen
- task: carry food to a picnic with something
  categories: [basket, backpack, box, plastic_bag]
  split: seen
- task: carry supplies on a hike with something
  categories: [backpack, shoulder_bag]
  split: seen
- task: bring snacks on a trip with something
  categories: [backpack, plastic_bag, box, shoulder_bag]
  split: seen
- task: carry wet clothes with something
  categories: [plastic_bag, basket]
  split: seen
- task: carry swimwear with something
  categories: [plastic_bag, backpack, shoulder_bag]
  split: seen
- task: collect eggs from the henhouse with something
  categories: [basket, bowl, box]
  split: seen
- task: collect toys with something
  categories: [basket, box, plastic_bag]
  split: unseen
- task: store toys with something
  categories: [box, basket]
  split: unseen
- task: pick up litter with something
  categories: [plastic_bag, basket, box]
  split: seen
- task: collect trash with something
  categories: [plastic_bag, box, basket]
  split: seen
- task: clean up after the dog with something
  categories: [plastic_bag, napkin]
  split: seen
- task: carry a cake with something
  categories: [box, tray, plate]
  split: unseen
- task: transport a pie with something
  categories: [box, tray, plate, basket]
  split: seen
- task: ship a package with something
  categories: [box, plastic_bag]
  split: unseen
- task: pack dishes for moving with something
  categories: [box, towel, plastic_bag]
  split: seen
- task: protect fragile glasses with something
  categories: [box, towel, napkin]
  split: seen
- task: store old magazines with something
  categories: [box, basket, plastic_bag]
  split: seen
- task: keep a book dry with something
  categories: [plastic_bag, backpack, umbrella, shoulder_bag]
  split: unseen
- task: keep a phone dry at the beach with something
  categories: [plastic_bag, box, shoulder_bag]
  split: unseen
- task: wipe the table with something
  categories: [sponge, towel, napkin]
  split: seen
- task: wipe the counter with something
  categories: [sponge, towel, napkin]
  split: seen
- task: clean the dishes with something
  categories: [sponge, brush, towel]
  split: seen
- task: scrub a pot with something
  categories: [brush, sponge]
  split: seen
- task: dry the dishes with something
  categories: [towel, napkin]
  split: seen
- task: dry hands with something
  categories: [towel, napkin]
  split: seen
- task: dry your face with something
  categories: [towel, napkin]
  split: seen
- task: wipe your mouth with something
  categories: [napkin, towel]
  split: seen
- task: wipe up spilled milk with something
  categories: [towel, sponge, napkin]
  split: seen
- task: mop up a spill with something
  categories: [sponge, towel, napkin]
  split: seen
- task: dust the shelf with something
  categories: [brush, towel, napkin, sponge]
  split: seen
- task: dust a lamp with something
  categories: [brush, towel, napkin]
  split: seen
- task: clean the keyboard with something
  categories: [brush, towel, napkin]
  split: seen
- task: clean a computer mouse with something
  categories: [napkin, towel, toothbrush]
  split: seen
- task: polish shoes with something
  categories: [brush, towel, sponge]
  split: seen
- task: clean muddy shoes with something
  categories: [brush, sponge, towel]
  split: seen
- task: scrub the sink with something
  categories: [sponge, brush, towel]
  split: seen
- task: clean the bathtub with something
  categories: [sponge, brush, towel]
  split: seen
- task: scrub the floor with something
  categories: [brush, sponge, towel]
  split: seen
- task: clean the grout with something
  categories: [toothbrush, brush, sponge]
  split: seen
- task: clean a bike chain with something
  categories: [toothbrush, brush, towel]
  split: seen
- task: clean jewelry with something
  categories: [toothbrush, towel]
  split: seen
- task: clean a window with something
  categories: [towel, sponge, napkin]
  split: seen
- task: wash a car with something
  categories: [sponge, towel, brush]
  split: unseen
- task: sweep crumbs off the table with something
  categories: [brush, napkin, towel, sponge]
  split: seen
- task: remove a label from a jar with something
  categories: [knife, sponge, spatula]
  split: unseen
- task: scrape gum off the floor with something
  categories: [knife, spatula, screwdriver]
  split: seen
- task: scrape ice off a car window with something
  categories: [spatula, ruler]
  split: seen
- task: clean a fish tank with something
  categories: [sponge, brush, toothbrush]
  split: seen
- task: wipe sweat off your face with something
  categories: [towel, napkin]
  split: seen
- task: blow your nose with something
  categories: [napkin, towel]
  split: seen
- task: brush teeth with something
  categories: [toothbrush]
  split: seen
- task: brush hair with something
  categories: [brush]
  split: seen
- task: wash your face with something
  categories: [towel, sponge]
  split: unseen
- task: take a bath with something
  categories: [sponge, towel]
  split: seen
- task: dry wet hair with something
  categories: [towel]
  split: seen
- task: dry off after a shower with something
  categories: [towel]
  split: seen
- task: wash a baby's face with something
  categories: [towel, sponge, napkin]
  split: seen
- task: rinse a toothbrush with something
  categories: [glass, cup, mug]
  split: unseen
- task: hold toothbrushes with something
  categories: [cup, glass, mug, pencil_cup]
  split: seen
- task: apply makeup with something
  categories: [brush, sponge]
  split: unseen
- task: paint your nails with something
  categories: [brush]
  split: seen
- task: feed the cat with something
  categories: [bowl, plate]
  split: seen
- task: give the dog water with something
  categories: [bowl, pot, cup]
  split: seen
- task: dry the dog after a walk with something
  categories: [towel]
  split: seen
- task: bathe the dog with something
  categories: [sponge, towel, brush]
  split: unseen
- task: brush the cat with something
  categories: [brush]
  split: seen
- task: feed the birds with something
  categories: [bowl, plate, cup]
  split: unseen
- task: water the plants with something
  categories: [pitcher, bottle, kettle, cup, mug, glass]
  split: seen
- task: water a small cactus with something
  categories: [glass, cup, paper_cup, bottle]
  split: seen
- task: carry water to the garden with something
  categories: [pitcher, pot, bottle, kettle]
  split: unseen
- task: collect rain water with something
  categories: [pot, bowl, pitcher]
  split: unseen
- task: pour water into a vase with something
  categories: [pitcher, bottle, kettle, glass, cup]
  split: seen
- task: plant seeds with something
  categories: [spoon, paper_cup, cup, pot]
  split: seen
- task: grow herbs with something
  categories: [pot, paper_cup, cup, mug]
  split: seen
- task: loosen the soil in a flower pot with something
  categories: [fork, spoon, spatula]
  split: unseen
- task: dig a hole with something
  categories: [spoon, spatula, fork, cup]
  split: seen
- task: build a sandcastle with something
  categories: [cup, bowl, paper_cup, spoon]
  split: unseen
- task: root a plant cutting with something
  categories: [glass, vase, bottle, cup]
  split: seen
- task: trim flower stems with something
  categories: [scissors, knife]
  split: seen
- task: display flowers with something
  categories: [vase, bottle, glass, pitcher, cup, mug]
  noun_template: display flowers in {object}
  split: seen
- task: arrange flowers with something
  categories: [vase, pitcher, bottle, glass]
  split: unseen
- task: keep a rose fresh with something
  categories: [vase, glass, bottle, cup]
  split: seen
- task: decorate the table with something
  categories: [vase, candle, bowl, tray]
  split: seen
- task: decorate the shelf with something
  categories: [vase, candle, book, basket]
  split: seen
- task: set a romantic mood with something
  categories: [candle, lamp]
  split: seen
- task: make the room smell nice with something
  categories: [candle]
  split: unseen
- task: light a dinner table with something
  categories: [candle, lamp]
  split: seen
- task: hold a burning candle with something
  categories: [plate, glass, tray]
  split: seen
- task: shield a candle from the wind with something
  categories: [glass, cup, vase]
  split: unseen
- task: put out a candle with something
  categories: [cup, glass, mug]
  split: seen
- task: hold up books on a shelf with something
  categories: [box, vase]
  split: seen
- task: light up the desk with something
  categories: [lamp, candle, phone, laptop]
  split: seen
- task: read in the dark with something
  categories: [lamp, candle, phone]
  split: unseen
- task: light up a dark room with something
  categories: [lamp, candle, phone]
  split: seen
- task: find the keys in the dark with something
  categories: [phone, lamp, candle]
  split: seen
- task: look under the bed with something
  categories: [phone, lamp]
  split: seen
- task: read a map at night with something
  categories: [phone, lamp, candle]
  split: unseen
- task: signal for help at night with something
  categories: [phone, lamp, candle]
  split: seen
- task: write notes with something
  categories: [pen, notebook, laptop, phone]
  split: seen
- task: write a letter with something
  categories: [pen, laptop, notebook]
  split: seen
- task: sign a document with something
  categories: [pen]
  split: seen
- task: take notes in class with something
  categories: [notebook, pen, laptop]
  split: seen
- task: jot down a phone number with something
  categories: [pen, notebook, phone]
  split: seen
- task: keep a diary with something
  categories: [notebook, book, pen, laptop]
  split: unseen
- task: sketch a drawing with something
  categories: [pen, brush, notebook]
  split: seen
- task: draw a map with something
  categories: [pen, notebook, ruler]
  split: seen
- task: make a shopping list with something
  categories: [pen, notebook, phone]
  split: seen
- task: write a birthday card with something
  categories: [pen]
  split: seen
- task: fill out a form with something
  categories: [pen, laptop]
  split: seen
- task: solve a math problem with something
  categories: [pen, notebook, laptop]
  split: seen
- task: do homework with something
  categories: [notebook, pen, book, laptop]
  split: seen
- task: keep score at a game with something
  categories: [pen, notebook, phone]
  split: seen
- task: write a report with something
  categories: [laptop, keyboard, pen, notebook]
  split: seen
- task: label a box with something
  categories: [pen, tape]
  split: seen
- task: label jars with something
  categories: [pen, tape]
  split: seen
- task: mark a spot on the wall with something
  categories: [pen, tape]
  split: seen
- task: mark a measurement with something
  categories: [pen, ruler]
  split: seen
- task: underline a sentence with something
  categories: [pen, ruler]
  split: seen
- task: draw a straight line with something
  categories: [ruler, book, notebook]
  split: unseen
- task: trace a circle with something
  categories: [cup, glass, plate, bowl, mug]
  split: seen
- task: point at a map with something
  categories: [ruler, pen]
  split: seen
- task: point at a slide with something
  categories: [ruler, pen]
  split: seen
- task: measure a line with something
  categories: [ruler]
  split: seen
- task: measure the length of a book with something
  categories: [ruler]
  split: unseen
- task: measure a picture frame with something
  categories: [ruler]
  split: seen
- task: check that a surface is straight with something
  categories: [ruler]
  split: seen
- task: stir paint with something
  categories: [ruler, spoon, screwdriver]
  split: seen
- task: hold pens with something
  categories: [pencil_cup, mug, cup, glass, box, paper_cup]
  noun_template: hold pens in {object}
  split: seen
- task: organize pencils with something
  categories: [pencil_cup, box, cup, mug]
  split: seen
- task: store stationery with something
  categories: [box, pencil_cup, backpack, basket]
  split: seen
- task: hold paper clips with something
  categories: [box, pencil_cup, bowl, cup]
  split: unseen
- task: store loose coins with something
  categories: [box, cup, mug, bowl, pencil_cup]
  split: seen
- task: hold keys by the door with something
  categories: [bowl, tray, basket]
  split: unseen
- task: keep documents organized with something
  categories: [box, tray]
  split: seen
- task: organize receipts with something
  categories: [box, notebook, plastic_bag]
  split: seen
- task: hold papers in a stack with something
  categories: [tray, box, stapler]
  split: unseen
- task: weigh down papers with something
  categories: [book, stapler, mug, phone]
  split: seen
- task: press a flower with something
  categories: [book, notebook]
  split: seen
- task: level a wobbly table with something
  categories: [notebook, book, napkin]
  split: seen
- task: prop open a door with something
  categories: [box, book, cushion]
  split: seen
- task: raise a laptop screen with something
  categories: [book, box, tray]
  split: seen
- task: prop up a phone with something
  categories: [book, mug, box]
  split: unseen
- task: swat a fly with something
  categories: [notebook, book, towel]
  split: seen
- task: fan yourself with something
  categories: [notebook, book]
  split: seen
- task: shade your eyes from the sun with something
  categories: [umbrella, book, notebook]
  split: unseen
- task: cut paper with something
  categories: [scissors, knife, ruler]
  split: seen
- task: cut a ribbon with something
  categories: [scissors, knife]
  split: unseen
- task: cut a string with something
  categories: [scissors, knife]
  split: seen
- task: cut fabric with something
  categories: [scissors, knife]
  split: unseen
- task: cut hair with something
  categories: [scissors]
  split: seen
- task: trim a photo with something
  categories: [scissors, knife]
  split: seen
- task: cut coupons from a newspaper with something
  categories: [scissors, knife, ruler]
  split: unseen
- task: open a parcel with something
  categories: [scissors, knife, screwdriver]
  split: seen
- task: open a letter with something
  categories: [knife, scissors, ruler]
  split: seen
- task: open a plastic package with something
  categories: [scissors, knife]
  split: seen
- task: staple papers with something
  categories: [stapler]
  split: seen
- task: fasten papers together with something
  categories: [stapler, tape]
  split: unseen
- task: attach a note to a document with something
  categories: [stapler, tape]
  split: seen
- task: bind a report with something
  categories: [stapler, tape]
  split: seen
- task: pin a note to a board with something
  categories: [stapler, tape]
  split: seen
- task: put up a flyer with something
  categories: [tape, stapler]
  split: unseen
- task: close a bag of chips with something
  categories: [tape, stapler]
  split: seen
- task: fix a hem with something
  categories: [stapler, tape]
  split: seen
- task: mend a torn bag with something
  categories: [tape, stapler]
  split: seen
- task: tape a box with something
  categories: [tape]
  split: seen
- task: seal a moving box with something
  categories: [tape]
  split: seen
- task: seal an envelope with something
  categories: [tape, stapler]
  split: seen
- task: fix a torn page with something
  categories: [tape]
  split: unseen
- task: stick a poster on the wall with something
  categories: [tape]
  split: seen
- task: wrap a gift with something
  categories: [tape, box, plastic_bag]
  split: seen
- task: type with something
  categories: [keyboard, laptop, phone]
  split: seen
- task: type an email with something
  categories: [keyboard, laptop, phone]
  split: seen
- task: write code with something
  categories: [laptop, keyboard]
  split: seen
- task: send an email with something
  categories: [laptop, phone]
  split: seen
- task: browse the web with something
  categories: [laptop, phone]
  split: seen
- task: edit a document with something
  categories: [laptop, keyboard, mouse]
  split: seen
- task: make a presentation with something
  categories: [laptop]
  split: seen
- task: attend a video meeting with something
  categories: [laptop, phone]
  split: unseen
- task: watch a movie with something
  categories: [laptop, phone]
  split: seen
- task: watch a video tutorial with something
  categories: [laptop, phone]
  split: seen
- task: video call the family with something
  categories: [laptop, phone]
  split: unseen
- task: enter numbers into a spreadsheet with something
  categories: [keyboard, laptop, mouse]
  split: seen
- task: chat online with something
  categories: [phone, laptop, keyboard]
  split: unseen
- task: click a button on the screen with something
  categories: [mouse, keyboard, laptop]
  split: seen
- task: move the cursor with something
  categories: [mouse, laptop, keyboard]
  split: unseen
- task: select text on a computer with something
  categories: [mouse, keyboard]
  split: seen
- task: scroll through a document with something
  categories: [mouse, laptop, phone]
  split: seen
- task: draw on a computer with something
  categories: [mouse, laptop, phone]
  split: seen
- task: play a video game with something
  categories: [laptop, phone, remote, keyboard, mouse]
  split: seen
- task: control a presentation with something
  categories: [remote, laptop, mouse, keyboard]
  split: unseen
- task: change the tv channel with something
  categories: [remote, phone]
  split: seen
- task: turn up the volume with something
  categories: [remote, phone, keyboard, laptop]
  split: seen
- task: switch off the tv with something
  categories: [remote, phone]
  split: seen
- task: pause a movie with something
  categories: [remote, phone, laptop, keyboard]
  split: seen
- task: control the air conditioner with something
  categories: [remote, phone]
  split: seen
- task: listen to music with something
  categories: [phone, laptop]
  split: seen
- task: listen to a podcast with something
  categories: [phone, laptop]
  split: unseen
- task: make a call with something
  categories: [phone, laptop]
  split: seen
- task: text a friend with something
  categories: [phone, laptop]
  split: seen
- task: take a photo with something
  categories: [phone, laptop]
  split: seen
- task: take a selfie with something
  categories: [phone]
  split: seen
- task: record a video with something
  categories: [phone, laptop]
  split: unseen
- task: scan a document with something
  categories: [phone, laptop]
  split: seen
- task: pay a bill with something
  categories: [phone, laptop]
  split: seen
- task: order food with something
  categories: [phone, laptop]
  split: seen
- task: set an alarm with something
  categories: [phone]
  split: unseen
- task: wake up on time with something
  categories: [phone]
  split: unseen
- task: time a boiling egg with something
  categories: [phone, laptop]
  split: unseen
- task: check the time with something
  categories: [phone, laptop]
  split: seen
- task: check the weather with something
  categories: [phone, laptop]
  split: seen
- task: find the way in a new city with something
  categories: [phone]
  split: seen
- task: look up a recipe with something
  categories: [phone, laptop, book]
  split: seen
- task: read a story with something
  categories: [book, phone, laptop, notebook]
  split: seen
- task: read a bedtime story with something
  categories: [book, phone, laptop]
  split: seen
- task: read the news with something
  categories: [phone, laptop]
  split: unseen
- task: study for an exam with something
  categories: [book, notebook, laptop]
  split: seen
- task: learn a new language with something
  categories: [book, laptop, phone]
  split: seen
- task: look up a word with something
  categories: [book, phone, laptop]
  split: unseen
- task: sit comfortably with something
  categories: [cushion, towel]
  noun_template: sit comfortably on {object}
  split: seen
- task: rest your head with something
  categories: [cushion, towel, backpack]
  split: seen
- task: make a chair softer with something
  categories: [cushion, towel]
  split: seen
- task: support your lower back with something
  categories: [cushion, towel, backpack]
  split: seen
- task: kneel on the floor with something
  categories: [cushion, towel]
  split: seen
- task: nap on the sofa with something
  categories: [cushion]
  split: seen
- task: sleep on a plane with something
  categories: [cushion, towel, backpack]
  split: seen
- task: elevate your feet with something
  categories: [cushion, box]
  split: seen
- task: sit cross-legged on the floor with something
  categories: [cushion, towel]
  split: seen
- task: sit on wet grass with something
  categories: [cushion, towel, plastic_bag]
  split: seen
- task: lie on the beach with something
  categories: [towel, cushion]
  split: seen
- task: do yoga with something
  categories: [towel, cushion]
  split: seen
- task: have a pillow fight with something
  categories: [cushion]
  split: seen
- task: work on a laptop in bed with something
  categories: [tray, cushion]
  split: seen
- task: do arm curls with something
  categories: [bottle, backpack]
  split: seen
- task: stay dry in the rain with something
  categories: [umbrella]
  split: unseen
- task: walk in a storm with something
  categories: [umbrella]
  split: unseen
- task: keep the sun off your head with something
  categories: [umbrella, towel]
  split: seen
- task: shade a baby from the sun with something
  categories: [umbrella, towel]
  split: seen
- task: reach under the sofa with something
  categories: [umbrella, ruler]
  split: unseen
- task: knock a ball out of a tree with something
  categories: [umbrella]
  split: seen
- task: dry off at the pool with something
  categories: [towel]
  split: seen
- task: hang a picture with something
  categories: [hammer, tape]
  split: seen
- task: hammer a nail with something
  categories: [hammer, pan]
  split: seen
- task: tighten a screw with something
  categories: [screwdriver, knife]
  split: seen
- task: loosen a screw with something
  categories: [screwdriver, knife]
  split: seen
- task: assemble furniture with something
  categories: [screwdriver, hammer]
  split: seen
- task: install a shelf with something
  categories: [screwdriver, hammer]
  split: seen
- task: build a birdhouse with something
  categories: [hammer, screwdriver]
  split: seen
- task: pull out a nail with something
  categories: [hammer, screwdriver]
  split: seen
- task: knock in a tent peg with something
  categories: [hammer, pan]
  split: seen
- task: pry open a paint can with something
  categories: [screwdriver, knife, spoon]
  split: unseen
- task: open a battery compartment with something
  categories: [screwdriver, knife]
  split: seen
- task: fix a loose cabinet handle with something
  categories: [screwdriver, knife]
  split: seen
- task: repair a toy with something
  categories: [screwdriver, tape]
  split: seen
- task: crack walnuts with something
  categories: [hammer, pan]
  split: seen
- task: crush ice with something
  categories: [hammer, pan]
  split: seen
- task: tenderize meat with something
  categories: [hammer, pan, fork]
  split: unseen
- task: flatten a chicken breast with something
  categories: [pan, hammer]
  split: seen
- task: scrape off old paint with something
  categories: [spatula, knife, screwdriver]
  split: seen
- task: apply putty with something
  categories: [spatula, knife]
  split: seen
- task: fill a crack in the wall with something
  categories: [spatula, knife]
  split: unseen
- task: apply glue with something
  categories: [brush, spatula]
  split: seen
- task: paint a fence with something
  categories: [brush]
  split: seen
- task: paint a picture with something
  categories: [brush, pen]
  split: seen
- task: play the drums at home with something
  categories: [pot, pan, box, spoon]
  split: unseen
- task: catch a spider with something
  categories: [glass, cup, paper_cup, box]
  split: seen
