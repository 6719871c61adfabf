# The goal library of the scripted decomposer (planning/decomposition).
#
# Each goal: its words (`name`), other phrasings (`aliases`) that the sentence-embedding
# matcher also compares against, the furniture `place` its objects go to (a furniture kind:
# desk, table, side_table, coffee_table, counter, shelf; or a furniture name), and its ordered
# `subtasks`. A sub-task is "<verb phrase> with something" (the knowledge base's form); it may
# override `place` and give a `count` (how many objects serve it; absent: one is enough).
# Loaded with yaml.safe_load and checked by planning/decomposition/goal_library.py.
version: 1
goals:
  - name: build up a space for working
    aliases: [set up a workspace, get the desk ready for work, prepare a desk to work at]
    place: desk
    subtasks:
      - {task: type with something}
      - {task: write notes with something}
      - {task: light up the desk with something}
      - {task: hold pens with something}
      - {task: drink coffee with something}

  - name: set the table for dinner
    aliases: [lay the table for a meal, get the dinner table ready, prepare the table for supper,
              lay the table with plates and cutlery]
    place: table
    subtasks:
      - {task: serve food with something}
      - {task: set a place at the table with something, count: 2}
      - {task: cut a steak with something, count: 2}
      - {task: drink water with something, count: 2}
      - {task: wipe your mouth with something, count: 2}

  - name: prepare a picnic
    aliases: [pack food for eating outdoors, get ready for a picnic in the park, pack a picnic basket]
    place: table
    subtasks:
      - {task: carry food to a picnic with something}
      - {task: slice bread with something}
      - {task: drink juice with something, count: 2}
      - {task: cover food at a picnic with something}
      - {task: sit on wet grass with something}

  - name: make a reading corner
    aliases: [set up a cosy spot for reading, create a nook to read books in, prepare a place to read]
    place: side_table
    subtasks:
      - {task: read a story with something}
      - {task: read in the dark with something}
      - {task: sit comfortably with something}
      - {task: drink tea with something}

  - name: pack a school bag
    aliases: [get the school things ready, prepare a backpack for class, pack everything for school]
    place: desk
    subtasks:
      - {task: carry school supplies with something}
      - {task: do homework with something}
      - {task: draw a straight line with something}
      - {task: cut paper with something}

  - name: set up a tea break
    aliases: [prepare afternoon tea, get ready for a cup of tea with biscuits, make time for tea]
    place: coffee_table
    subtasks:
      - {task: boil water with something}
      - {task: pour tea with something}
      - {task: drink tea with something, count: 2}
      - {task: offer cookies to guests with something}
      - {task: hand out drinks with something}

  - name: clean the desk
    aliases: [wipe down the desk, tidy and clean the work surface, clear the desk of dirt and crumbs]
    place: desk
    subtasks:
      - {task: wipe the table with something}
      - {task: clean electronic screens with something}
      - {task: clean the keyboard with something}
      - {task: sweep crumbs off the table with something}
      - {task: collect trash with something}

  - name: cook dinner
    aliases: [prepare a hot meal, make supper in the kitchen, cook food on the stove, cook a meal, make dinner,
              prepare the evening meal]
    place: counter
    subtasks:
      - {task: cut vegetables with something}
      - {task: cook pasta with something}
      - {task: simmer a sauce with something}
      - {task: taste the sauce with something}

  - name: make breakfast
    aliases: [prepare the morning meal, get breakfast ready, set out breakfast]
    place: table
    subtasks:
      - {task: eat cereal with something}
      - {task: spread butter with something}
      - {task: drink juice with something}
      - {task: drink coffee with something}

  - name: get ready to go out in the rain
    aliases: [prepare for a rainy walk, get ready for bad weather outside, pack for going out when it rains]
    place: side_table
    subtasks:
      - {task: protect items from rain with something}
      - {task: stay dry in the rain with something}
      - {task: carry personal belongings with something}
      - {task: make a call with something}

  - name: set up a movie night
    aliases: [get ready to watch a film, prepare for watching movies on the sofa, arrange a film evening]
    place: coffee_table
    subtasks:
      - {task: watch a movie with something}
      - {task: change the tv channel with something}
      - {task: serve chips at a party with something}
      - {task: drink juice with something, count: 2}
      - {task: sit comfortably with something}

  - name: tidy up the living room
    aliases: [put the lounge in order, clear up the clutter in the sitting room, declutter the living room]
    place: shelf
    subtasks:
      - {task: store toys with something}
      - {task: store old magazines with something}
      - {task: collect trash with something}
      - {task: display flowers with something}
      - {task: wipe the table with something, place: coffee_table}

  - name: fix a wobbly shelf
    aliases: [do a small home repair, repair the furniture, mend a loose shelf]
    place: counter
    subtasks:
      - {task: check that a surface is straight with something}
      - {task: tighten a screw with something}
      - {task: hammer a nail with something}

  - name: wrap a present
    aliases: [wrap a birthday gift, pack up a gift for a friend, prepare a present to give]
    place: table
    subtasks:
      - {task: wrap a gift with something}
      - {task: cut a ribbon with something}
      - {task: tape a box with something}
      - {task: write a birthday card with something}

  - name: water the plants
    aliases: [give the flowers water, look after the houseplants, water the flowers]
    place: side_table
    subtasks:
      - {task: water the plants with something}
      - {task: display flowers with something}
      - {task: mop up a spill with something}

  - name: get ready for bed
    aliases: [prepare for going to sleep, do the bedtime routine, get set for the night]
    place: side_table
    subtasks:
      - {task: brush teeth with something}
      - {task: keep water by the bed with something}
      - {task: read a bedtime story with something}
      - {task: set an alarm with something}

  - name: do office paperwork
    aliases: [sort out documents, deal with the paperwork, organise papers and letters]
    place: desk
    subtasks:
      - {task: staple papers with something}
      - {task: cut paper with something}
      - {task: sign a document with something}
      - {task: write notes with something}
      - {task: keep documents organized with something}

  - name: wash the dishes
    aliases: [do the washing up, do the dishes, clean the plates and cups, scrub the dirty dishes]
    place: counter
    subtasks:
      - {task: clean the dishes with something}
      - {task: scrub a pot with something}
      - {task: dry the dishes with something}

  - name: make hot chocolate
    aliases: [prepare a cup of cocoa, make a warm chocolate drink, mix a hot cocoa]
    place: counter
    subtasks:
      - {task: boil water with something}
      - {task: melt chocolate with something}
      - {task: stir the chocolate with something}
      - {task: sip hot cocoa with something}

  - name: get ready for grocery shopping
    aliases: [prepare to go to the supermarket, get set to buy food at the shop, prepare for a shopping trip]
    place: side_table
    subtasks:
      - {task: make a shopping list with something}
      - {task: carry groceries with something}
      - {task: pay a bill with something}
