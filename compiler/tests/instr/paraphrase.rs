//! Paraphrases lower to the same steps as their canonical form: synonyms, fillers, a context
//! sentence, punctuation and case, ordering words.

use super::render::run;

const GROUPS: &[(&str, &[&str])] = &[
    (
        "put the mug on the plate",
        &[
            "Place the mug onto the plate.",
            "please set the mug on top of the plate",
            "Could you put the mug on the plate for me?",
            "I want you to position the mug on the plate right now",
            "Our guests are arriving soon, put the mug on the plate.",
            "PUT   THE MUG ON THE PLATE!!!",
            "quickly stack the mug upon the plate",
            "move the mug onto the plate",
            "kindly drop the mug on the plate",
            "Can you please put the mug on the plate?",
            "The mug on the plate, please.",
            "the mug onto the plate",
        ],
    ),
    (
        "pick up the bowl and place it in the basket",
        &[
            "grab the bowl, then put it into the basket",
            "Pick the bowl up and then drop it inside the basket.",
            "take the bowl. After that, store it in the basket",
            "Lift the bowl and insert it into the basket please",
            "get the bowl; place it in the basket",
            "after picking up the bowl, put it in the basket",
            "put it in the basket after you grab the bowl",
            "before you put it in the basket, grasp the bowl",
        ],
    ),
    (
        "open the drawer and put the bowl inside",
        &[
            "pull open the drawer, and then put the bowl inside",
            "put the bowl inside after opening the drawer",
            "before putting the bowl inside, open the drawer",
            "First open the drawer. Then place the bowl inside.",
            "Open the drawer; next, put the bowl inside!",
        ],
    ),
    (
        "turn on the stove",
        &[
            "switch on the stove",
            "turn the stove on",
            "activate the stove",
            "ignite the stove",
            "light the stove",
            "Can you switch the stove on?",
            "power on the stove",
        ],
    ),
    (
        "turn off the stove",
        &[
            "switch off the stove",
            "turn the stove off",
            "deactivate the stove",
            "shut off the stove",
            "switch the stove off please",
        ],
    ),
    (
        "close the microwave",
        &[
            "shut the microwave",
            "could you close the microwave",
            "Close the microwave.",
        ],
    ),
    (
        "put the chocolate pudding to the right of the plate",
        &[
            "place the chocolate pudding right of the plate",
            "set the chocolate pudding on the right side of the plate",
        ],
    ),
    (
        "rotate the knob left",
        &[
            "turn the knob to the left",
            "turn the knob counterclockwise",
            "twist the knob left",
            "turn the knob counter-clockwise",
        ],
    ),
    (
        "push the plate to the stove",
        &[
            "slide the plate to the stove",
            "shove the plate towards the stove",
            "move the plate to the stove",
        ],
    ),
    (
        "put the alphabet soup and the tomato sauce in the basket",
        &["put both the alphabet soup and the tomato sauce in the basket"],
    ),
    (
        "put the yellow and white mug on the plate",
        &[
            "put the yellow-white mug on the plate",
            "Put the Yellow and White mug on the plate",
        ],
    ),
    (
        "put the mug on the plate and put the bowl in the basket",
        &[
            "The mug on the plate, the bowl in the basket, please.",
            "the mug on the plate, and the bowl in the basket",
        ],
    ),
    (
        "put the alphabet soup in the basket and put the cream cheese in the basket",
        &[
            "the alphabet soup goes in the basket, and so does the cream cheese",
            "The alphabet soup goes in the basket and so does the cream cheese.",
        ],
    ),
    (
        "put the mug in the microwave and close the microwave",
        &[
            "the mug should be put in the microwave, and then the microwave closed",
            "the mug should go in the microwave, and then the microwave shut",
        ],
    ),
    (
        "put the mug on the plate and put the pudding to the right of the plate",
        &[
            "the mug goes on the plate, and the pudding goes to the right of the plate",
            "put the mug on the plate and the pudding to the right-hand side of the plate",
        ],
    ),
    (
        "switch the lamp on and switch the led off",
        &["switch the lamp on and the led off"],
    ),
    (
        "put the bowl in the drawer and pick the bowl out",
        &["put the bowl in the drawer for a moment, then lift the bowl out again"],
    ),
    (
        "pick the bowl",
        &["pick up the bowl", "pick the bowl up", "lift the bowl up"],
    ),
];

#[test]
fn paraphrases_lower_like_their_canonical_form() {
    for (canonical, variants) in GROUPS {
        let c = run(canonical);
        assert!(
            c.errors().is_empty() && !c.steps.is_empty(),
            "`{canonical}`\n{}",
            c.rendered()
        );
        for v in *variants {
            let r = run(v);
            assert!(r.errors().is_empty(), "`{v}`\n{}", r.rendered());
            assert_eq!(r.summary(), c.summary(), "`{v}` differs from `{canonical}`");
        }
    }
}

/// A request without a verb is reported as read like "i need ...", once per clause.
#[test]
fn a_request_without_a_verb_is_noted() {
    let r = run("The mug on the plate, the bowl in the basket, please.");
    assert_eq!(r.codes(), ["N0107", "N0107"]);
}

/// A sentence without a verb that is a topic for the clause after it stays a mention.
#[test]
fn a_topic_before_a_clause_is_not_a_request() {
    let r = run("the bowl on the stove, put it on the plate");
    assert_eq!(r.steps.len(), 1, "{}", r.rendered());
    assert_eq!(r.codes(), ["N0101"], "{}", r.rendered());
}

/// The context sentence is reported, not silently dropped.
#[test]
fn context_is_noted() {
    let r = run("Our guests are arriving soon, put the mug on the plate.");
    assert_eq!(r.codes(), ["N0101"]);
}
