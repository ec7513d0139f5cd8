"""The command grammar of the episodic memory's dataset.

A command is composed: a wrapper (a bare order, politeness, an indirect
request, a follow-up to an earlier command) around a verb phrase of the
family, which may name the target (`{x}`; `{p}` is a tidy's place), and,
sometimes, a mention that leaves the task as it is ("... on the table", "...
for my family").  Casing and typos come on top (`dataset.Generator`).

Phrases cover what a person says beyond the paper's examples: plurals and
quantifiers ("water all the yellow pots", "put every toy in its box"),
indirect requests ("the plants look thirsty") and follow-ups ("oh, and ...
too"), which ask only for the new thing.  The held-out lists are never used
in training: the phrasing split is made of them alone.
"""

from __future__ import annotations

#: Wrappers around a verb phrase: orders, politeness, questions, indirect
#: requests and follow-ups.
WRAPPERS = [
    "{}", "please {}", "{} please", "could you {}", "can you {}", "would you {}", "will you {}",
    "i want you to {}", "i need you to {}", "hey robot {}", "robot {}", "{} for me", "go ahead and {}",
    "please {} now", "{} now", "would you please {}", "could you please {}", "can you please {}",
    "i would like you to {}", "i'd like you to {}", "{} thanks", "kindly {}", "{} if you can",
    "help me and {}", "you should {}",
    # politeness and indirect requests
    "do you think you could {}", "i was hoping you could {}", "is it possible to {}", "any chance you could {}",
    "{} if you don't mind", "{} when you get a chance", "{}, thank you", "{} please and thank you",
    "hello robot, {}", "hi, {}", "excuse me, {}", "sorry, could you {}", "okay robot, {}", "alright, {}",
    "could you maybe {}", "i'd appreciate it if you could {}",
    # follow-ups: they ask for the new thing only
    "oh, and {} too", "also {}", "and {} as well", "{} as well", "oh and also {}", "one more thing, {}",
    "while you're at it, {}", "and then {}", "after that, {}", "next, {}", "now {} too", "and could you {}",
]
#: Wrappers and phrases kept out of training, for the held-out phrasing split.
HELD_OUT_WRAPPERS = {"would you be so kind as to {}", "do me a favour and {}", "{} right away", "quick {}",
                     "oh, and {} while you're there", "if it's no trouble, {}"}

#: Verb phrases per family; {x} is the named target (filled by the generator).
PHRASES: dict[str, list[str]] = {
    "toys": ["put my toys in the boxes", "sort those toys out", "arrange toys", "arrange the toys",
             "tidy up the toys", "clean up the toys", "put the toys away", "put away my toys",
             "sort the toys into the boxes", "put each toy in its box", "organize the toys",
             "put the toys into the toy boxes", "clear the toys off the table", "throw the toys in the boxes",
             "put the blocks in the boxes", "sort the blocks", "store the toys", "clean the toys up",
             "put all the toys in their boxes", "put every toy in its box", "put each toy into its box",
             "sort all of the toys", "tidy the toys away", "the toys are a mess", "pick up the toys",
             "put the toys back in their boxes", "put away all the toys", "clear up the toys",
             "tidy the toys into their boxes", "put both toys away", "sort the two toys", "get the toys sorted",
             "the kids left their toys out", "put the toys where they belong", "box the toys"],
    "watering": ["water the {x} pot", "water the {x} flowerpot", "watering my {x} flowerpot", "water my {x} pot",
                 "give the {x} pot some water", "water the {x} plant", "pour water on the {x} pot",
                 "water his pots", "water the pots", "water the flowers", "water all the pots", "water my plants",
                 "give the plants some water", "water the plants", "watering the flowers",
                 # plurals, quantifiers and modifiers on plurals
                 "water the {x} pots", "water the {x} flowerpots", "water all the {x} pots",
                 "water every {x} pot", "water each {x} flowerpot", "water both {x} pots", "water the two {x} pots",
                 "give the {x} pots some water", "the {x} plants look thirsty",
                 "water all of the {x} plants", "watering {x} pots", "water your {x} pots", "water my {x} plants",
                 "water the {x} ones",
                 "water every pot", "water each pot", "water both pots", "water all of the flowerpots",
                 "water all the plants", "the plants look thirsty", "the flowers need water", "my plants are dry",
                 "give every plant some water", "water the two pots", "water the pot", "water the flowerpot",
                 "water the plant", "water them all", "water each of the plants", "watering"],
    "toast": ["make me a toast", "toast the {x}", "could i have a toasted {x}", "make toast", "toast some bread",
              "toast my {x}", "make me toast", "i want a toast", "toast the bread", "heat up the {x}",
              "warm the {x} in the toaster", "put the {x} in the toaster", "i'd like some toast",
              "give me a toasted {x}",
              "toast me a {x}", "toast a {x} for me", "i'd like a toasted {x}", "can i get a toasted {x}",
              "make me a {x} toast", "i want the {x} toasted", "toast one {x}", "pop the {x} in the toaster",
              "crisp up the {x}", "i'm in the mood for a toasted {x}", "toast the {x} for breakfast",
              "make me some toast", "i'd love some toast", "toast a slice", "breakfast toast please",
              "make toast for breakfast", "heat some bread in the toaster", "toast something for me"],
    "cereal": ["make me a cereal", "give me something to eat with milk", "make cereal", "prepare a cereal",
               "prepare breakfast", "make me breakfast", "i want cereal", "serve me some cereal",
               "pour me a bowl of cereal", "make a bowl of cereal", "i'm hungry for cereal",
               "fix me a cereal", "get me some cereal with milk", "make breakfast",
               "make me a bowl of cereal", "i'd like cereal with milk", "cereal please", "can i have some cereal",
               "i want breakfast", "get breakfast ready", "put cereal and milk in a bowl", "serve breakfast",
               "pour cereal and milk", "make me a cereal with milk", "fix breakfast", "breakfast time",
               "make cereal for my family", "i could eat some cereal", "cereal with milk please",
               "prepare my cereal", "get my breakfast ready", "make us some cereal"],
    "drinks": ["i want some {x}", "can you give me {x}", "give me {x}", "give me some {x}", "bring me {x}",
               "pour me some {x}", "i would like {x}", "get me some {x}", "pour the {x}", "serve {x}",
               "i'm thirsty", "give me something to drink", "i need some {x}", "pass me the {x}",
               "add some {x}", "put some {x} in it",
               "i'd like some {x}", "could i have some {x}", "can i get some {x}", "i'd love some {x}",
               "fetch me some {x}", "may i have some {x}", "pour some {x} for me", "some {x} please", "{x} please",
               "grab me the {x}", "hand me some {x}", "sprinkle some {x}", "squeeze some {x}",
               "add a little {x}", "i could use some {x}", "i feel like having some {x}", "i'd like some {x} please",
               "something to drink please", "i need a drink", "get me a drink", "pour me a drink",
               "i'm so thirsty", "can i have a drink"],
    "tidy": ["arrange the {x} to the {p}", "put the {x} on the {p}", "move the {x} to the {p}",
             "place the {x} on the {p}", "put the cereal and the milk on the {p}", "arrange the breakfast on the {p}",
             "bring the {x} to the {p}", "set the {x} on the {p}", "tidy the {x} onto the {p}",
             "clear the breakfast onto the {p}", "put everything for breakfast on the {p}",
             "take the {x} to the {p}", "put the {x} onto the {p}", "set the {x} down on the {p}",
             "move the {x} over to the {p}", "get the {x} onto the {p}", "i want the {x} on the {p}",
             "the {x} goes on the {p}", "put the breakfast things on the {p}", "move the cereal and milk to the {p}",
             "tidy the breakfast onto the {p}", "put the breakfast stuff on the {p}",
             "put the cereals and the milks on the {p}", "put the cereal and milk on the {p}",
             "take the milk and cereal over to the {p}", "put the cereal and milk back on the {p}"],
    "drink on request": ["bring me a cup of {x}", "i want a cup of {x}", "give me a cup of {x}",
                         "pour me a cup of {x}", "can i have a cup of {x}", "get me a cup of {x}",
                         "a cup of {x}", "fill my cup with {x}", "pour {x} into the cup", "serve me {x} in a cup",
                         "i'd like a cup of {x}",
                         "could i have a cup of {x}", "a cup of {x} please", "i'd love a cup of {x}",
                         "make me a cup of {x}", "fill a cup with {x}", "put some {x} in a cup",
                         "pour some {x} into my cup", "one cup of {x}", "get a cup of {x} for me",
                         "bring me a cup with {x}", "cup of {x} please"],
}
HELD_OUT_PHRASES: dict[str, list[str]] = {
    "toys": ["put all the playthings into their boxes", "gather the toys into the boxes"],
    "watering": ["sprinkle some water over the {x} pot", "the {x} pot needs water", "my {x} pots look dry",
                 "the plants seem dry"],
    "toast": ["could you toast the {x}", "i fancy a toasted {x}"],
    "cereal": ["i'd love a bowl of cereal with milk", "breakfast cereal please"],
    "drinks": ["could you fetch me some {x}", "let me have some {x}"],
    "tidy": ["carry the {x} over to the {p}", "leave the {x} on the {p}"],
    "drink on request": ["could you fill a cup with {x}", "a nice cup of {x} for me"],
}

#: The words an order starts with.  A phrase that starts otherwise is a
#: statement or a wish ("the plants look thirsty", "i'd like some toast"),
#: which only `STATEMENT_WRAPPERS` fit ("could you the plants look thirsty"
#: is no English).
ORDER_VERBS = {"put", "sort", "arrange", "tidy", "clean", "organize", "clear", "throw", "store", "pick", "get",
               "box", "water", "watering", "give", "pour", "toast", "make", "heat", "warm", "pop", "crisp",
               "prepare", "serve", "fix", "bring", "pass", "add", "fetch", "grab", "hand", "sprinkle", "squeeze",
               "move", "place", "set", "take", "fill", "carry", "leave", "gather"}
STATEMENT_WRAPPERS = [
    "{}", "{} please", "hey robot {}", "robot {}", "{} thanks", "{}, thank you", "hello robot, {}", "hi, {}",
    "excuse me, {}", "okay robot, {}", "alright, {}", "oh, and {} too", "also {}", "and {} as well",
    "oh and also {}", "one more thing, {}", "{} please and thank you", "sorry, {}", "{} now",
]
HELD_OUT_STATEMENT_WRAPPERS = {"{} right away", "oh, and {} while you're there", "if it's no trouble, {}"}


def is_order(phrase: str) -> bool:
    return phrase.split()[0] in ORDER_VERBS


#: Mentions that leave a family's task as it is, appended now and then.  A
#: tidy takes none: its place is part of what it asks.
MENTIONS = ["on the table", "using what is on the table", "with what's on the table", "here", "for me",
            "for my family", "for the kids", "for us", "in the kitchen", "right here", "over here",
            "from the table", "at the table", "this morning", "real quick"]
HELD_OUT_MENTIONS = {"with the things on the table", "for my guests"}
