# What people come to each class of object for: the affordance vocabulary of the L3a semantic
# step (README "Affordances"). Written by asking of each class "what does someone come here
# for?", not from logged instructions. Data, not code: edit it for your building.
#
# classes:    one entry per POI `class_name` of this map's POI files; `en` and `ro` list short
#             phrases a person might say when that object is what they need.
# attributes: phrases for every POI (of any class) whose attribute of that name is true, e.g.
#             `seating: true` on the radiator and the chair.
# not_here:   places people ask for that this building does not have: when one of them is the
#             best match, the step escalates instead of answering with the nearest thing it has.
classes:
  restroom:
    en:
      - toilet
      - bathroom
      - washroom
      - lavatory
      - wc
      - the loo
      - go to the toilet
      - use the bathroom
      - pee
      - wash my hands
      - a sink and a mirror
      - freshen up
      - clean a stain off my clothes
      - feeling sick and need to throw up
      - change a diaper
      - fix my hair or makeup
      - nature calls
    ro:
      - toaletă
      - baie
      - grup sanitar
      - WC
      - să merg la toaletă
      - să mă spăl pe mâini
      - o chiuvetă și o oglindă
      - să mă împrospătez
      - să curăț o pată de pe haine
      - mi-e rău, vreau să vomit
      - să schimb scutecul
  emergency_exit:
    en:
      - exit
      - way out
      - entrance
      - way in
      - leave the building
      - get out of here
      - go outside
      - evacuate
      - escape from a fire or danger
      - emergency exit
    ro:
      - ieșire
      - intrare
      - ieșirea de urgență
      - să ies din clădire
      - să plec de aici
      - să ies afară
      - evacuare
  laboratory:
    en:
      - lab
      - laboratory
      - classroom
      - workshop
      - a lecture or class
      - a lab session or practical work
      - manufacturing lab
      - where the class takes place
    ro:
      - laborator
      - sală de curs
      - atelier
      - curs sau seminar
      - ora de laborator
      - laborator de fabricație
  # Session E's POI file names the wall-mounted object correctly as a fire extinguisher; the
  # original file calls it a fire hydrant. Both classes mean the same thing to a person.
  fire hydrant:
    en:
      - fire extinguisher
      - extinguisher
      - put out a fire
      - something to stop a fire
      - fire safety equipment
      - something is burning
    ro:
      - stingător
      - extinctor
      - să sting un incendiu
      - ceva ce arde
      - echipament de stingere a incendiilor
  fire extinguisher:
    en:
      - fire extinguisher
      - extinguisher
      - put out a fire
      - something to stop a fire
      - fire safety equipment
      - something is burning
    ro:
      - stingător
      - extinctor
      - să sting un incendiu
      - ceva ce arde
      - echipament de stingere a incendiilor
  radiator:
    en:
      - radiator
      - heater
      - heating
      - warm up
      - somewhere warm
      - I am cold
      - dry wet clothes
    ro:
      - calorifer
      - încălzire
      - să mă încălzesc
      - un loc cald
      - mi-e frig
      - să usuc hainele ude
  potted plant:
    en:
      - plant
      - plants
      - flowers
      - greenery
      - something green
      - water the plants
      - nature
    ro:
      - plantă
      - plante
      - flori
      - ghiveci
      - verdeață
      - să ud florile
  chair:
    en:
      - chair
      - a chair to sit on
    ro:
      - scaun
  window:
    en:
      - window
      - look outside
      - the view
      - daylight
    ro:
      - fereastră
      - geam
      - să mă uit afară
      - lumină naturală
attributes:
  seating:
    en:
      - seat
      - sit down
      - a place to sit
      - rest my legs
      - take a break and relax
      - wait sitting down
    ro:
      - loc de stat jos
      - să stau jos
      - un loc unde să stau
      - să mă odihnesc
      - să iau o pauză
  opens:
    en:
      - fresh air
      - open a window
      - cool down, it is too hot
      - air out the stuffy room
    ro:
      - aer curat
      - să deschid geamul
      - mi-e cald
      - să mă răcoresc
not_here:
  en:
    - cafeteria
    - canteen
    - food
    - coffee
    - snack or vending machine
    - kitchen
    - drinking water
    - elevator
    - stairs
    - another floor
    - library
    - office
    - secretariat or reception
    - printer or photocopier
    - parking
    - lecture hall or auditorium
    - gym
    - shower
    - cloakroom
    - first aid or defibrillator
    - phone charging or power outlet
    - server room
    - mailroom
    - smoking area
    - cash machine
    - bed to sleep
  ro:
    - cantină
    - mâncare
    - cafea
    - automat de cafea
    - bucătărie
    - apă de băut
    - lift
    - scări
    - alt etaj
    - bibliotecă
    - birou
    - secretariat
    - imprimantă
    - parcare
    - amfiteatru
    - sală de sport
    - duș
    - garderobă
    - trusă de prim ajutor
    - priză pentru telefon
