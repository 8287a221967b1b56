# A lesson for a class: open it as /app?lesson=silo-effect (one step: &step=3).
# The format (app/lesson.py checks it on load, naming the file, the step and the field):
#   title: the lesson's title
#   steps: a list; each step has
#     title     a few words
#     view      the tab beside the force map: basecurve, saturation, dem, distribution, silo
#     scene     the explorer's parameters, as in presets.yml (others take the defaults);
#               the DEM (dem: true) and the silo's settings (silo_D, solid, ...) too
#     text      one or two short sentences (at most 30 words)
#     question  what to predict before the picture shows (at most 16 words)
#     choices   two or three short answers (at most 6 words each)
#     answer    the right one, word for word one of the choices
#     reveal    what the picture shows, said after "Show me" (at most 35 words)
# Every number a sentence quotes is checked against granpack by tests/test_app_lesson.py.
title: The silo effect
steps:
  - title: Water in a tube
    view: basecurve
    scene: {m: 10, layers: 200, phi: 0.0, eps: 15.0, load: none, spread: 0.0}
    text: "No friction at the walls (φ = 0), as for water in a tube: the walls hold nothing up."
    question: "Make the column twice as deep. The pressure on the base…"
    choices: ["doubles", "grows a little", "stays the same"]
    answer: "doubles"
    reveal: "It doubles: 28 kPa under 100 layers, 55 kPa under 200. The base carries every grain, so the pressure grows in step with the depth."
  - title: Wall friction
    view: basecurve
    scene: {m: 10, layers: 400, phi: 15.0, eps: 15.0, load: none, spread: 0.0}
    text: "Now the grains rub on the walls (φ = 15°)."
    question: "Twice as deep again: the pressure on the base…"
    choices: ["doubles", "levels off", "falls"]
    answer: "levels off"
    reveal: "It levels off near 41 kPa: 29 kPa under 200 layers, 36 kPa under 400, where water would press 110 kPa. The walls carry the rest: the silo effect."
  - title: Force chains
    view: basecurve
    scene: {m: 10, layers: 60, phi: 15.0, eps: 15.0, load: none, spread: 0.05, seed: 1}
    text: "Each line on the map is a contact between two grains: the darker and wider, the harder it pushes."
    question: "Where do the grains push hardest?"
    choices: ["at the top", "deep down", "the same everywhere"]
    answer: "deep down"
    reveal: "Deep down: a contact at the base pushes 5 times as hard as one 10 layers down. Each carries the grains above it, less what the walls hold."
  - title: A point load
    view: basecurve
    scene: {m: 10, layers: 60, phi: 15.0, eps: 15.0, load: point, magnitude: 1000.0,
            spread: 0.0}
    text: "A heavy load, 1000 grains' weight, presses on the one middle grain at the top."
    question: "Where does its force go?"
    choices: ["straight down under it", "out along two chains", "it stays at the top"]
    answer: "out along two chains"
    reveal: "Out along two chains that reach both walls 9 layers down: grains pass force along their contacts, at a slant, not straight down."
  - title: Where the model stops
    view: basecurve
    scene: {m: 10, layers: 300, phi: 15.0, eps: 25.0, load: none, spread: 0.4, seed: 1}
    text: "Grains of very different sizes (spread 0.4) and rough grains (ε = 25°)."
    question: "Can two touching grains pull on each other?"
    choices: ["yes", "no, they only push"]
    answer: "no, they only push"
    reveal: "No. Here the model would need contacts that pull (blue): below layer 222 it no longer holds, and its curve turns grey. It also needs θ + ε below 90°."
  - title: Real grains
    view: dem
    scene: {m: 10, layers: 60, phi: 15.0, eps: 15.0, load: none, spread: 0.05, seed: 1,
            dem: true, protocol: mobilised}
    text: "The same column poured as discs in a computer (a DEM): real grains, beside the model."
    question: "Does the model put more weight on the base than the real grains?"
    choices: ["more", "about the same", "less"]
    answer: "more"
    reveal: "More: at 60 layers the model's base load is 1.4 times the DEM's. The model is a simple picture of real grains."
  - title: A real silo
    view: silo
    scene: {silo_D: 4.0, silo_height: 20.0, solid: wheat, wall: D2, silo_rho: 0.0}
    text: "A steel silo 4 m wide, filled 20 m deep with wheat. Without wall friction its floor would carry 180 kPa."
    question: "What does the floor carry?"
    choices: ["about 180 kPa", "about 45 kPa", "more than 180 kPa"]
    answer: "about 45 kPa"
    reveal: "About 43 kPa by the standard for silos (EN 1991-4), a quarter of the straight line's 180 kPa with no wall friction: the walls carry the rest."
