# Romanian -> English glossary for the L3a semantic step (README "Romanian").
#
# The step's model (all-MiniLM-L6-v2) was trained on English: on Romanian it matches subwords,
# not meaning. Before the step, a Romanian instruction is glossed into English word by word,
# longest phrase first, and the English gloss goes through the semantic cascade as an English
# instruction would. The gloss is crude ("ma dor picioarele" -> "my feet hurt" works because the
# idiom is listed whole; word order is otherwise kept) but the model reads it.
#
# Language data, not map data: it lists everyday Romanian for a building's corridors (needs,
# body and comfort, rooms and fixtures, directions, the function words around them), not the
# names of one map's places; those (cb204, lab codes) pass through unchanged. Keys are written
# with diacritics for readability and matched without them (so "fără" and "fara" are one key);
# an inflected word that is not listed is tried without its definite article ("caloriferul" ->
# "calorifer"). A gloss may be empty ("") for a word that only carries grammar. A word the
# glossary does not know and the map does not use leaves the instruction untranslated: it
# escalates, as before (see `sasctl/resolve/semantic/glossary.py`).
#
# phrases: multi-word idioms, matched before single words.
# words:   one word each.
phrases:
  # needs and requests
  am nevoie de: i need
  am nevoie să: i need to
  am nevoie: i need
  e nevoie de: i need
  aș vrea să: i would like to
  aș vrea: i would like
  vreau să: i want to
  trebuie să: i have to
  trebuie la: i have to go to the
  te rog: please
  vă rog: please
  du-mă: take me
  du mă: take me
  duceți-mă: take me
  condu-mă: guide me
  conduceți-mă: guide me
  arată-mi: show me
  ajută-mă: help me
  unde e: where is
  unde este: where is
  unde sunt: where are
  unde pot: where can i
  unde mă pot: where can i
  pe unde se iese: where is the way out
  pe unde: which way
  se iese: is the way out
  e vreun: is there a
  e vreo: is there a
  este vreun: is there a
  este vreo: is there a
  există: there is
  pe aici: around here
  # body, comfort and state
  mi-e frig: i am cold
  mi e frig: i am cold
  mi-e un frig de crap: i am freezing
  mi e un frig de crap: i am freezing
  tremur de frig: i am shivering with cold
  e frig: it is cold
  mi-e cald: i am hot
  mi e cald: i am hot
  e cald: it is hot
  unde e cald: where is it warm
  unde este cald: where is it warm
  e prea cald: it is too hot
  mi-e foame: i am hungry
  mi e foame: i am hungry
  mi-e sete: i am thirsty
  mi e sete: i am thirsty
  mi-e rău: i feel sick
  mi e rau: i feel sick
  mi-e somn: i am sleepy
  mi e somn: i am sleepy
  mă dor picioarele: my feet hurt
  ma dor picioarele: my feet hurt
  mă doare: it hurts
  nu mai pot sta în picioare: i cannot stand any longer
  stat în picioare: been standing
  sta în picioare: stand
  în picioare: standing
  stau jos: sit down
  sta jos: sit down
  stat jos: sit down
  să mă așez: to sit down
  să mă spăl pe mâini: to wash my hands
  să mă spăl pe față: to wash my face
  mă spăl pe mâini: wash my hands
  spăl pe mâini: wash my hands
  să mă spăl: to wash up
  să mă uit afară: to look outside
  mă uit afară: look outside
  să mă uit pe geam: to look out of the window
  mă uit pe geam: look out of the window
  mă uit: look
  să mă încălzesc: to warm up
  mă încălzesc: warm up
  m-aș încălzi: i would warm up
  să mă răcoresc: to cool down
  mă răcoresc: cool down
  să mă odihnesc: to rest
  mă odihnesc: rest
  mă pot odihni: can i rest
  să mă aranjez: to freshen up
  mă aranjez: freshen up
  fac pipi: pee
  o gură de aer: a breath of fresh air
  gură de aer: breath of fresh air
  aer curat: fresh air
  aer proaspăt: fresh air
  lumină naturală: natural light
  de urgență: emergency
  grup sanitar: restroom
  grupul sanitar: the restroom
  toaleta de dame: the ladies toilet
  baia de dame: the ladies toilet
  miroase a fum: it smells of smoke
  miroase a: it smells of
  se deschide: opens
  se închide: closes
  ce bine ar fi: it would be nice to have
  cât e ceasul: what time is it
  prim ajutor: first aid
  de fapt: actually
  un pic: a bit
  cel mai apropiat: the nearest
  cea mai apropiată: the nearest
  în afară: outside
  nord-est: north east
  nord-vest: north west
  sud-est: south east
  sud-vest: south west
  în curând: soon
  toată ziua: all day
  mi s-a făcut rău: i feel sick
  se află: is
  se poate: can one
  foarte cald: very hot
  îngrozitor de cald: terribly hot
  ce cald e: it is so hot
  cum ajung la: how do i get to
  cum ajung: how do i get
  vă rog frumos: please
  mă doare capul: my head hurts
  scaun cu rotile: wheelchair
  ușa din spate: the back door
  intrarea principală: the main entrance
  ieșirea de urgență: the emergency exit
  în spatele: behind
  în fața: in front of
  am fost: i was
  mi-e greață: i feel nauseous
  mi e greata: i feel nauseous
  mi-e sete: i am thirsty
  nu mai pot: i cannot any longer
  de la: from
  bună ziua: hello
  frig de crapă pietrele: freezing cold
  mă sufoc: i am suffocating
  frânt de oboseală: exhausted
  mort de oboseală: exhausted
  de oboseală: from tiredness
  am tot mers: i have been walking
  de lângă: next to
  de pe: "on"
  mi s-a: my
  s-a: ""
  s-o: it
  o să: going to
  mi-e: i am
  mi e: i am
  # general everyday Romanian (round 5): negated verbs that still ask, breath, heat, smell
  să văd afară: to look outside
  e foarte frig: it is very cold
  foarte frig: very cold
  pe hol: in the hallway
  mă doare piciorul: my leg hurts
  mă dor: my hurt
  e frig pe hol: it is cold in the hallway
  nu mă simt bine: i feel unwell
  nu mă simt prea bine: i feel unwell
  nu pot respira: i cannot breathe
  nu mai rezist: i cannot take it any longer
  nu uita să: remember to
  nu uitați să: remember to
  nu uita de: remember
  nu uita: remember
  nu știu unde: i wonder where
  nu știu: i wonder
  nu găsesc: i am looking for
  nu găsim: we are looking for
  îmi trag sufletul: catch my breath
  să-mi trag sufletul: to catch my breath
  sa mi trag sufletul: to catch my breath
  trag sufletul: catch my breath
  ud leoarcă: soaking wet
  ud până la piele: soaked to the skin
  uda leoarcă: soaking wet
  miroase a ars: it smells of burning
  a ars: of burning
  mă doare spatele: my back hurts
  ma doare spatele: my back hurts
  cât timp: while
  în timp ce: while
  degetele amorțite: numb fingers
  mi-au amorțit: are numb
  la căldură: somewhere warm
  # intensifiers: "mi-e un frig de nu mai pot", "e cald de nu se mai poate" (unbearably)
  de nu mai pot: ""
  de nu se mai poate: ""
  de nu se poate: ""
  nu mai pot de: i am worn out from
  nu mai pot de cald: i am too hot
  mor de cald: i am dying of heat
  mor de frig: i am freezing
  nu-mi mai simt: i can no longer feel my
  nu mai simt: i can no longer feel
  aer închis: stuffy air
  am terminat: i am done
  pe azi: for today
  tura de noapte: the night shift
  lumina zilei: daylight
  a pornit alarma: the alarm went off
  mă ustură ochii: my eyes sting
  trec pe la: stop by
  femeia de serviciu: the cleaner
  aer stătut: stale air
  trage curent: there is a draft
  înghețate bocnă: frozen solid
words:
  # everyday words (round 6: the development sets' unknown words, said of any building)
  ghivece: potted plants
  parte: side
  simt: feel
  pierdut: lost
  terminat: finished
  gata: done
  groaznic: awful
  serios: seriously
  dublă: double
  adevărat: real
  spătar: backrest
  neapărat: really
  iasă: get out
  noapte: night
  tură: shift
  suntem: we are
  elevi: pupils
  putem: we can
  atât: so
  emoționată: nervous
  emoționat: nervous
  eliberează: is free
  înăbușeală: stuffiness
  cafeaua: the coffee
  cafele: coffees
  pipi: pee
  chiuvetă: sink
  refac: redo
  evacuez: evacuate
  evacuăm: evacuate
  pornit: started
  ochii: the eyes
  ecran: screen
  privi: look
  trec: pass
  liniștească: calm
  stătut: stale
  vaselină: grease
  termin: finish
  oliță: potty
  toată: all
  poze: photos
  orice: any
  # function words
  la: to
  de: of
  din: from
  dintre: among
  lângă: next to
  în: in
  într: in
  pe: "on"
  cu: with
  fără: without
  pentru: for
  spre: towards
  către: towards
  până: until
  după: after
  înainte: before
  între: between
  sub: under
  peste: over
  și: and
  sau: or
  dar: but
  ci: but
  iar: and
  apoi: then
  deci: so
  ca: that
  că: that
  dacă: if
  când: when
  unde: where
  ce: what
  care: which
  cine: who
  cât: how much
  cum: how
  acum: now
  aici: here
  acolo: there
  undeva: somewhere
  acasă: home
  oriunde: anywhere
  oricare: any
  un: a
  o: a
  una: one
  niște: some
  vreun: any
  vreo: any
  alt: another
  altă: another
  cealaltă: the other one
  celălalt: the other one
  cei: those
  cel: the one
  cea: the one
  al: of
  a: of
  ale: of
  ai: of
  eu: i
  tu: you
  el: he
  ea: she
  noi: we
  meu: my
  mea: my
  mei: my
  mele: my
  tău: your
  ta: your
  nostru: our
  noastră: our
  lui: his
  ei: her
  lor: their
  mă: me
  ma: me
  mi: me
  îmi: my
  imi: my
  te: you
  ne: us
  ii: ""
  iti: ""
  hai: come on
  nevoie: need
  se: ""
  s: ""
  să: to
  sa: to
  ar: would
  aș: i would
  am: i have
  are: has
  e: is
  este: is
  sunt: i am
  era: was
  fi: be
  nu: not
  mai: more
  foarte: very
  prea: too
  puțin: a little
  ceva: something
  tot: all
  toate: all
  bine: well
  repede: quickly
  urgent: urgent
  urgență: emergency
  întâi: first
  încă: still
  pls: please
  # verbs
  vreau: i want
  vrea: want
  trebuie: must
  pot: can
  poți: can you
  găsesc: find
  caut: i am looking for
  merg: go
  mergi: go
  mergem: let us go
  du: take
  duce: take
  vino: come
  vin: i come
  ajung: get to
  ies: get out
  iese: comes out
  ieșit: came out
  plec: leave
  stau: stay
  sta: stay
  stat: stayed
  aștept: wait
  așteaptă: waits
  văd: see
  vedea: see
  uit: look
  deschid: open
  deschide: open
  închid: close
  ud: water
  udat: got wet
  usuc: dry
  usca: dry
  încălzi: warm up
  încălzesc: warm up
  odihni: rest
  odihnesc: rest
  spăl: wash
  printez: print
  încărca: charge
  lua: take
  fac: do
  face: do
  cred: i think
  vomit: vomit
  vărsat: spilled
  întârzii: i am late
  începe: starts
  trecut: passed
  tremur: shiver
  miroase: smells
  # rooms, fixtures, things
  toaletă: toilet
  toalete: toilets
  toilet: toilet
  baie: bathroom
  wc: wc
  laborator: lab
  laboratoare: labs
  sală: room
  curs: class
  cursul: the class
  seminar: seminar
  oră: hour
  prezentare: presentation
  examen: exam
  scaun: chair
  scaune: chairs
  calorifer: radiator
  radiator: radiator
  fereastră: window
  ferestre: windows
  geam: window
  plantă: plant
  plante: plants
  floare: flower
  flori: flowers
  ghiveci: potted plant
  verdeață: greenery
  stingător: fire extinguisher
  extinctor: fire extinguisher
  hidrant: fire hydrant
  incendiu: fire
  foc: fire
  fum: smoke
  ieșire: exit
  intrare: entrance
  hol: hall
  coridor: corridor
  clădire: building
  ușă: door
  perete: wall
  colț: corner
  capăt: end
  spate: back
  etaj: floor
  cantină: canteen
  cafea: coffee
  automat: vending machine
  lift: elevator
  scări: stairs
  bibliotecă: library
  secretariat: secretariat
  birou: office
  imprimantă: printer
  parcare: parking
  telefon: phone
  trusă: kit
  facultate: faculty
  facultății: of the faculty
  colet: parcel
  aer: air
  lumină: light
  soare: sun
  cer: sky
  vreme: weather
  ploaie: rain
  haine: clothes
  geacă: jacket
  cămașă: shirt
  mănuși: gloves
  pată: stain
  ulei: oil
  strung: lathe
  mâini: hands
  mâinile: hands
  picioare: legs
  picioarele: legs
  nas: nose
  # people
  femei: women
  femeie: woman
  femeilor: women
  bărbați: men
  bărbat: man
  bărbaților: men
  dame: ladies
  doamnă: lady
  doamnei: of the lady
  domn: gentleman
  domni: gentlemen
  băiat: boy
  fată: girl
  profesoară: professor
  profesor: professor
  profesoare: professor
  prieten: friend
  prietenul: the friend
  coleg: colleague
  colegul: the colleague
  copil: child
  # qualities and directions
  frig: cold
  cald: warm
  călduț: warm
  obosit: tired
  obosită: tired
  udă: wet
  ude: wet
  negru: black
  neagră: black
  roșu: red
  roșie: red
  curat: clean
  natural: natural
  naturală: natural
  proaspăt: fresh
  îngrozitor: terribly
  irespirabil: stuffy
  pline: full
  plin: full
  nord: north
  sud: south
  est: east
  vest: west
  estic: eastern
  vestic: western
  doi: two
  chimie: chemistry
  fabricație: manufacturing
  loc: place
  jos: down
  sus: up
  ultimul: last
  primul: first
  evită: avoid
  ferește: keep away
  ajutor: help
  făcut: made
  află: find out
  cam: rather
  maro: brown
  alb: white
  albă: white
  albastru: blue
  albastră: blue
  galben: yellow
  galbenă: yellow
  gri: grey
  cineva: someone
  nimeni: nobody
  pahar: cup
  arunc: throw away
  gunoi: trash
  baia: the bathroom
  băile: the bathrooms
  sticlă: glass
  dinspre: facing
  sufoc: suffocate
  frânt: broken
  oboseală: tiredness
  mult: much
  multă: much
  mulți: many
  închis: closed
  închisă: closed
  deschis: open
  deschisă: open
  lăsat: left
  uitat: forgotten
  vizită: visit
  mers: walking
  jumătate: half
  doar: only
  băut: drunk
  apă: water
  fete: girls
  fetelor: of the girls
  băieților: of the boys
  principală: main
  principal: main
  mic: small
  mică: small
  mare: big
  nou: new
  vechi: old
  stânga: left
  dreapta: right
  aproape: near
  departe: far
  mulțumesc: thank you
  scuze: sorry
  scuzați: excuse me
  copilul: the child
  bebeluș: baby
  bebelușul: the baby
  scutec: diaper
  mâncare: food
  sete: thirst
  rece: cold
  răcoare: coolness
  umbră: shade
  zgomot: noise
  liniște: quiet
  liniștit: quiet
  liniștită: quiet
  citesc: i read
  citi: read
  învăț: i study
  învăța: study
  lucrez: i work
  lucra: work
  telefonez: i phone
  vorbesc: i talk
  întâlnesc: i meet
  întâlnim: we meet
  aștepta: wait
  colega: the colleague
  profesorul: the professor
  student: student
  studentă: student
  studenți: students
  vizitator: visitor
  curier: courier
  pachet: package
  livrare: delivery
  livrez: i deliver
  cheie: key
  card: card
  ecuson: badge
  evacuare: evacuation
  arde: burns
  miros: smell
  amețit: dizzy
  amețită: dizzy
  leșin: i faint
  greață: nausea
  picior: leg
  genunchi: knee
  cârje: crutches
  pauză: break
  relaxez: relax
  relaxa: relax
  înăbușit: stuffy
  înăbușitor: stifling
  zăpușeală: sultry heat
  transpir: i am sweating
  înghețat: frozen
  înghețată: frozen
  îngheț: i freeze
  uscat: dry
  murdar: dirty
  murdară: dirty
  murdare: dirty
  pătat: stained
  lipicios: sticky
  lipicioase: sticky
  vopsea: paint
  spăla: wash
  șervețel: tissue
  hârtie: paper
  oglindă: mirror
  machiaj: makeup
  păr: hair
  dinți: teeth
  vedere: view
  peisaj: landscape
  fotografie: photo
  poză: photo
  natură: nature
  verde: green
  copac: tree
  mijloc: middle
  vizavi: opposite
  culoar: corridor
  parter: ground floor
  acesta: this
  aceasta: this
  asta: this
  ăsta: this
  acel: that
  acea: that
  fiecare: each
  niciun: "no"
  chiar: really
  destul: enough
  câteva: a few
  minut: minute
  minute: minutes
  ore: hours
  azi: today
  astăzi: today
  mâine: tomorrow
  ieri: yesterday
  dimineață: morning
  seară: evening
  imediat: immediately
  curând: soon
  deja: already
  zi: day
  ziua: the day
  au: they have
  avem: we have
  aveți: you have
  vrei: you want
  vreți: you want
  vrem: we want
  poate: maybe
  putea: could
  puteți: can you
  ajuta: help
  ajutați: help
  arătați: show
  spune: tell
  spuneți: tell
  știți: do you know
  știu: i know
  găsi: find
  caută: looks for
  căutăm: we look for
  mergeți: go
  plecăm: we leave
  ieși: get out
  intru: i enter
  intra: enter
  intrăm: we enter
  stăm: we stay
  așez: sit
  așeza: sit
  odihnă: rest
  dorm: sleep
  somn: sleep
  mănânc: eat
  beau: drink
  bea: drink
  fumez: smoke
  încarc: charge
  printa: print
  las: leave
  lăsa: leave
  pun: put
  iau: take
  duc: carry
  aduc: bring
  curăț: clean
  curăța: clean
  răcori: cool down
  închide: close
  vadă: see
  uita: look
  repara: repair
  verific: check
  verifica: check
  inspectez: inspect
  schimb: change
  schimba: change
  # a clitic or short form written with a hyphen ("unde-i", "m-aș", "l-am", "dă-mi")
  i: is
  m: me
  l: it
  dă: give
  voie: permission
  încotro: where to
  careva: anyone
  grăbesc: hurry
  cameră: room
  încăpere: room
  ușii: of the door
  ferestrei: of the window
  liber: free
  liberă: free
  ocupat: occupied
  ocupată: occupied
  frumos: nice
  frumoasă: nice
  comod: comfortable
  comodă: comfortable
  confortabil: comfortable
  stai: stay
  șed: sit
  șezi: sit
  respir: breathe
  respira: breathe
  doresc: i wish
  dori: wish
  duci: take
  condu: guide
  arată: show
  vomita: vomit
  doare: hurts
  dor: hurt
  cap: head
  burtă: belly
  stomac: stomach
  pantofi: shoes
  umbrelă: umbrella
  geantă: bag
  rucsac: backpack
  încărcător: charger
  priză: socket
  sandviș: sandwich
  gustare: snack
  fund: end
  înăuntru: inside
  înapoi: back
  drept: straight
  # the article of a word written with a hyphen ("WC-ul", "toilet-ul")
  ul: ""
  # general everyday Romanian (round 5): numbers, time, drinks, clothes, body, slang
  unu: one
  două: two
  trei: three
  patru: four
  cinci: five
  șase: six
  șapte: seven
  opt: eight
  nouă: nine
  zece: ten
  timp: time
  timpul: the time
  orei: hour
  secundă: second
  ceai: tea
  ceaiul: the tea
  suc: juice
  bere: beer
  fular: scarf
  fularul: the scarf
  căciulă: hat
  pulover: sweater
  haina: the coat
  degete: fingers
  degetele: fingers
  amorțit: numb
  amorțite: numb
  amorțiți: numb
  căldură: warmth
  leoarcă: soaked
  spatele: back
  capul: head
  ars: burnt
  fumul: the smoke
  sufletul: breath
  trag: catch
  aranjez: tidy
  aranja: tidy
  trb: must
  tb: must
  vr: want
  buda: toilet
  budă: toilet
  colegii: colleagues
  colegele: colleagues
  colegi: colleagues
  sudic: southern
  nordic: northern
  sudică: southern
  nordică: northern
  estică: eastern
  vestică: western
  pornim: we start
  pornesc: i start
  fierbinte: hot
  umed: damp
  negrul: the black
  stricat: broken
  stricată: broken
  colțul: the corner
  peretele: the wall
  holul: the hall
  culoarul: the corridor
  coridorul: the corridor
  scaunul: the chair
  cheile: the keys
  chei: keys
  ochelari: glasses
  ochelarii: the glasses
  laptop: laptop
  examenul: the exam
  vizitatori: visitors
  grup: group
  grupul: the group
  pachetul: the package
  coletul: the parcel
  trimis: sent
  laborantul: the lab technician
  laborant: lab technician
  încet: slowly
  afară: outside
  însărcinată: pregnant
  gravidă: pregnant
  piciorul: the leg
  durere: pain
  bolnav: sick
  bolnavă: sick
  transpirat: sweaty
