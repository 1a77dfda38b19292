# What people come to each class of object for: the affordance vocabulary of the L3a semantic
# step (README "Affordances"). Written by asking of each class "what does someone come here
# for?", not from logged instructions. Data, not code: edit it for your building.
#
# classes:    one entry per POI `class_name` of this map's POI files; `en` and `ro` list short
#             phrases a person might say when that object is what they need.
# attributes: phrases for every POI (of any class) whose attribute of that name is true, e.g.
#             `seating: true` on the radiator and the chair.
# values:     words people use for an attribute value that tells the instances of a class apart
#             (`type: women` / `type: men` of the restrooms), so a class answer goes to the one
#             they name, and escalates when they name two.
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
      - I spilled something on my clothes
      - wipe a stain off my shirt
      - wash my face
      - blow my nose
      - brush my teeth
      - I need to pee
      - relieve myself
      - restroom
      - men's room
      - ladies' room
      - the gents
      - the ladies
      - powder room
      - take a leak
      - I really need to go
      - wash up
      - tidy myself up
      - my hands are dirty
      - I drank too much
      - I drank too much coffee
      - the coffee went straight through me
      - I drank a lot of water
      - I feel nauseous
      - splash water on my face
      - clean the toilets
      - look in a mirror
      - put in or take out my contact lenses
      - get changed
      - change my clothes
      - my hands are sticky
      - wash the dirt off my hands
      - I need a wee
      - the potty
      - change a nappy
      - throw up
      - I am going to vomit
      - I need to go
      - a bathroom break
      - my hands are greasy
      - I got paint on my hands
      - I feel like throwing up
      - check how I look in a mirror
      - change into my work clothes
      - loo
      - I need the ladies
      - I need the gents
      - the ladies' toilet
      - the gents' toilet
      - I am about to burst
      - I can't hold it much longer
      - go number two
      - my mascara is running
      - my makeup is smudged
      - wash oil or grease off my hands
      - I have ink on my fingers
      - scrub my hands clean
      - mop the restroom floor
      - restock the toilet paper and paper towels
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
      - am vărsat ceva pe haine
      - să mă spăl pe față
      - să mă spăl
      - îmi suflu nasul
      - trebuie să fac pipi
      - closet
      - o oglindă
      - să mă schimb de haine
      - am mâinile murdare
      - să-mi aranjez părul
      - trebuie să merg la baie
      - am mâinile unsuroase
      - mi-e greață
      - să mă schimb
      - toaleta de femei
      - toaleta de bărbați
      - am mâinile pline de ulei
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
      - go home
      - meet someone outside
      - step outside to make a phone call
      - leave
      - my shift is over
      - go out
      - the hall doors
      - the fire alarm is ringing
      - the alarm went off
      - get out fast
      - how do I get out
      - catch my bus
      - my taxi is waiting outside
      - meet my ride outside
      - evacuation route
      - I am done for the day
      - heading home
      - I am going home
      - the way out of the building
    ro:
      - ieșire
      - intrare
      - ieșirea de urgență
      - să ies din clădire
      - să plec de aici
      - să ies afară
      - evacuare
      - să merg acasă
      - să ies
      - să plec
      - a sunat alarma de incendiu
      - cum ies de aici
      - vine taxiul
      - să prind autobuzul
      - traseul de evacuare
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
      - my lecture starts soon
      - a seminar
      - do an experiment
      - work on my project
      - attend a course
      - where the students study
      - a practical session
      - attend class
      - deliver a package
      - drop off a parcel or delivery
    ro:
      - laborator
      - sală de curs
      - atelier
      - curs sau seminar
      - ora de laborator
      - laborator de fabricație
      - cursul meu începe curând
      - seminar
      - să fac un experiment
      - să lucrez la proiect
      - unde învață studenții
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
      - I smell smoke
      - inspect the fire extinguisher
      - a fire broke out
      - there are flames
      - smoke is coming out of a device
      - an electrical fire
      - a bin is on fire
      - something is smoking
      - the red thing on the wall
      - a red canister mounted on the wall
      - the red cylinder on the wall
    ro:
      - stingător
      - extinctor
      - să sting un incendiu
      - ceva ce arde
      - echipament de stingere a incendiilor
      - a luat foc
      - e un incendiu
      - iese fum
      - chestia roșie de pe perete
  fire extinguisher:
    en:
      - fire extinguisher
      - extinguisher
      - put out a fire
      - something to stop a fire
      - fire safety equipment
      - something is burning
      - a fire broke out
      - there are flames
      - smoke is coming out of a device
      - an electrical fire
      - a bin is on fire
      - something is smoking
      - the red thing on the wall
      - a red canister mounted on the wall
      - the red cylinder on the wall
    ro:
      - stingător
      - extinctor
      - să sting un incendiu
      - ceva ce arde
      - echipament de stingere a incendiilor
      - a luat foc
      - e un incendiu
      - iese fum
      - chestia roșie de pe perete
  radiator:
    en:
      - radiator
      - heater
      - heating
      - warm up
      - somewhere warm
      - I am cold
      - dry wet clothes
      - warm my hands
      - it is freezing
      - dry my jacket or gloves
      - a warm spot
      - it is freezing in here
      - I am shivering
      - it is like a fridge
      - my hands are cold
      - I got soaked in the rain
      - my clothes are wet
      - my fingers are numb
      - thaw out
      - it is ice cold here
      - it is cold in the corridor
      - the heating is off
      - somewhere warm to sit
      - I am chilly
      - my feet are freezing
      - warm up my hands
      - my hair is wet
    ro:
      - calorifer
      - încălzire
      - să mă încălzesc
      - un loc cald
      - mi-e frig
      - să usuc hainele ude
      - să îmi încălzesc mâinile
      - am înghețat
      - e frig
      - să îmi usuc geaca
      - sunt ud de la ploaie
      - am degetele înghețate
      - să mă usuc
      - e un frig cumplit
      - sunt înghețat
      - să mă încălzesc puțin
      - mi-e frig la mâini
  potted plant:
    en:
      - plant
      - plants
      - flowers
      - greenery
      - something green
      - water the plants
      - nature
      - something alive and green
      - look at flowers
      - a nice calm spot with plants
      - I miss nature
      - relax near some plants
      - water the flowers
      - take a photo of a plant
      - look after the plants
      - check on the plants
      - see something green
      - check if the plants need water
      - a quiet green corner
    ro:
      - plantă
      - plante
      - flori
      - ghiveci
      - verdeață
      - să ud florile
      - ceva verde
      - să văd florile
      - să mă uit la plante
      - să fotografiez o plantă
      - să am grijă de plante
  chair:
    en:
      - chair
      - a chair to sit on
      - a chair
      - somewhere to sit and work
    ro:
      - scaun
      - un scaun
      - să stau pe un scaun
  window:
    en:
      - window
      - look outside
      - the view
      - daylight
      - see the sky
      - check the weather
      - look out of the window
      - natural light
      - see what is outside
      - see the outside world
      - a photo of the view
      - sunlight
      - see if it is raining
      - watch the sunset
      - take a picture of the campus
      - somewhere with a view
      - rest my eyes from the screen
      - look at something far away
      - somewhere sunny
      - get some sun
    ro:
      - fereastră
      - geam
      - să mă uit afară
      - lumină naturală
      - să văd cerul
      - să văd cum e vremea
      - să mă uit pe geam
      - să văd afară
      - să văd dacă plouă
attributes:
  seating:
    en:
      - seat
      - sit down
      - a place to sit
      - rest my legs
      - take a break and relax
      - wait sitting down
      - I am tired
      - my feet hurt
      - sit for a while
      - somewhere to rest
      - I have been standing for hours
      - my back hurts
      - my knee hurts
      - take the weight off my feet
      - somewhere comfortable
      - chill for a bit
      - a short rest
      - sit and read
      - a quick nap
      - I feel dizzy
      - I am exhausted
      - wait comfortably
      - I need to rest
      - somewhere to wait
      - wait for someone
      - I have been on my feet all day
      - I have been walking for ages
      - I feel weak
      - sit down for a few minutes
      - catch my breath
      - I can't stand any longer
      - I can't stay on my feet
      - rest my feet
      - take a seat
      - my legs are tired
      - I am worn out
      - sit and wait for my appointment
      - I walk with a cane
      - I use crutches
      - I am pregnant and need to sit
      - my legs feel like jelly
      - I have been standing all day
      - close my eyes for a few minutes
      - rest for a bit
    ro:
      - loc de stat jos
      - să stau jos
      - un loc unde să stau
      - să mă odihnesc
      - să iau o pauză
      - sunt obosit
      - mă dor picioarele
      - să mă așez
      - să aștept undeva
      - să-mi trag sufletul
      - sunt frânt de oboseală
      - un loc unde să aștept
      - să mă așez puțin
      - mă dor picioarele de atâta stat
      - să stau jos puțin
  opens:
    en:
      - fresh air
      - open a window
      - cool down, it is too hot
      - air out the stuffy room
      - it is too warm
      - I am hot
      - let some air in
      - breathe fresh air
      - it is stuffy in here
      - the air is stale
      - I am sweating
      - it is boiling
      - I am overheating
      - I can hardly breathe
      - cool off
      - it is sweltering
      - I am boiling
      - get some air
      - I need oxygen
      - ventilate the corridor
      - it is hot in this corridor
    ro:
      - aer curat
      - să deschid geamul
      - mi-e cald
      - să mă răcoresc
      - e prea cald
      - să intre aer
      - să respir aer curat
      - mă sufoc
      - e îngrozitor de cald
      - am nevoie de aer
      - să aerisesc
not_here:
  en:
    - cafeteria
    - canteen
    - something to eat
    - I am hungry
    - get a coffee
    - a cup of coffee
    - coffee machine
    - buy a drink
    - snack or vending machine
    - kitchen
    - drinking water
    - elevator
    - stairs
    - go upstairs or downstairs to another floor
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
    - someone collapsed or is injured and needs first aid
    - phone charging or power outlet
    - server room
    - mailroom
    - the mail room or post room
    - drop off a package or parcel at the front desk
    - smoking area
    - I want to smoke a cigarette
    - the staff room or a lounge
    - cash machine
    - bed to sleep
    - microwave to heat food
    - fridge
    - prayer room
    - lockers
    - lost and found
    - sofa or couch
    - water fountain
    - nurse or infirmary
    - wifi password
    - trash bin
    - a meeting or conference room
    - the garden or courtyard
    - a balcony or terrace
    - the security desk
    - the IT help desk
    - a computer room
    - a bike rack
    - a pharmacy
    - a shop to buy something
    # Other things on a wall: not the extinguisher ("the red sign on the wall"); not "alarm",
    # which is a reason to leave (the exits).
    - a sign on the wall
    - a button on the wall
  ro:
    - cantină
    - ceva de mâncare
    - mi-e foame
    - o cafea
    - să beau o cafea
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
    - cuptor cu microunde
    - frigider
    - canapea
    - dulapuri
    - cabinet medical
    - coș de gunoi
    - sală de ședințe
    - grădină sau curte
    - balcon sau terasă
    - paza clădirii
    - sala de calculatoare
    - farmacie
    - magazin
    - un semn pe perete
    - un buton pe perete
values:
  women:
    en: [woman, women, female, lady, ladies, girl, girls, powder]
    ro: [femei, femeie, doamne, doamna, fete, fată]
  men:
    en: [man, men, male, gents, gentlemen, guy, guys, boy, boys]
    ro: [bărbați, bărbat, domni, domnul, băieți, băiat]
  # the hall's exit (`type: exit`) and CB203's exit side (`entrance: exit`): the door one leaves by
  exit:
    en: [leave, leaving]
