//! The 40 LIBERO development instructions (tests/libero/*/*.bddl, `(:language ...)`) lower
//! to the op sequence the sentence states (the checker adds implicit picks later).

use super::render::{np, run, step};
use nsvla_compiler::instr::ast::{ArgValue, NounPhrase};

/// Suite/file stem -> ops.
const EXPECTED: &[(&str, &[&str])] = &[
    ("libero_10/KITCHEN_SCENE3_turn_on_the_stove_and_put_the_moka_pot_on_it", &["turn_on", "place_on"]),
    ("libero_10/KITCHEN_SCENE4_put_the_black_bowl_in_the_bottom_drawer_of_the_cabinet_and_close_it", &["place_in", "close"]),
    ("libero_10/KITCHEN_SCENE6_put_the_yellow_and_white_mug_in_the_microwave_and_close_it", &["place_in", "close"]),
    ("libero_10/KITCHEN_SCENE8_put_both_moka_pots_on_the_stove", &["place_on"]),
    ("libero_10/LIVING_ROOM_SCENE1_put_both_the_alphabet_soup_and_the_cream_cheese_box_in_the_basket", &["place_in"]),
    ("libero_10/LIVING_ROOM_SCENE2_put_both_the_alphabet_soup_and_the_tomato_sauce_in_the_basket", &["place_in"]),
    ("libero_10/LIVING_ROOM_SCENE2_put_both_the_cream_cheese_box_and_the_butter_in_the_basket", &["place_in"]),
    ("libero_10/LIVING_ROOM_SCENE5_put_the_white_mug_on_the_left_plate_and_put_the_yellow_and_white_mug_on_the_right_plate", &["place_on", "place_on"]),
    ("libero_10/LIVING_ROOM_SCENE6_put_the_white_mug_on_the_plate_and_put_the_chocolate_pudding_to_the_right_of_the_plate", &["place_on", "place_rel"]),
    ("libero_10/STUDY_SCENE1_pick_up_the_book_and_place_it_in_the_back_compartment_of_the_caddy", &["pick", "place_in"]),
    ("libero_goal/open_the_middle_drawer_of_the_cabinet", &["open"]),
    ("libero_goal/open_the_top_drawer_and_put_the_bowl_inside", &["open", "place_in"]),
    ("libero_goal/push_the_plate_to_the_front_of_the_stove", &["push_to"]),
    ("libero_goal/put_the_bowl_on_the_plate", &["place_on"]),
    ("libero_goal/put_the_bowl_on_the_stove", &["place_on"]),
    ("libero_goal/put_the_bowl_on_top_of_the_cabinet", &["place_on"]),
    ("libero_goal/put_the_cream_cheese_in_the_bowl", &["place_on"]),
    ("libero_goal/put_the_wine_bottle_on_the_rack", &["place_on"]),
    ("libero_goal/put_the_wine_bottle_on_top_of_the_cabinet", &["place_on"]),
    ("libero_goal/turn_on_the_stove", &["turn_on"]),
    ("libero_object/pick_up_the_alphabet_soup_and_place_it_in_the_basket", &["pick", "place_in"]),
    ("libero_object/pick_up_the_bbq_sauce_and_place_it_in_the_basket", &["pick", "place_in"]),
    ("libero_object/pick_up_the_butter_and_place_it_in_the_basket", &["pick", "place_in"]),
    ("libero_object/pick_up_the_chocolate_pudding_and_place_it_in_the_basket", &["pick", "place_in"]),
    ("libero_object/pick_up_the_cream_cheese_and_place_it_in_the_basket", &["pick", "place_in"]),
    ("libero_object/pick_up_the_ketchup_and_place_it_in_the_basket", &["pick", "place_in"]),
    ("libero_object/pick_up_the_milk_and_place_it_in_the_basket", &["pick", "place_in"]),
    ("libero_object/pick_up_the_orange_juice_and_place_it_in_the_basket", &["pick", "place_in"]),
    ("libero_object/pick_up_the_salad_dressing_and_place_it_in_the_basket", &["pick", "place_in"]),
    ("libero_object/pick_up_the_tomato_sauce_and_place_it_in_the_basket", &["pick", "place_in"]),
    ("libero_spatial/pick_up_the_black_bowl_between_the_plate_and_the_ramekin_and_place_it_on_the_plate", &["pick", "place_on"]),
    ("libero_spatial/pick_up_the_black_bowl_from_table_center_and_place_it_on_the_plate", &["pick", "place_on"]),
    ("libero_spatial/pick_up_the_black_bowl_in_the_top_drawer_of_the_wooden_cabinet_and_place_it_on_the_plate", &["pick", "place_on"]),
    ("libero_spatial/pick_up_the_black_bowl_next_to_the_cookie_box_and_place_it_on_the_plate", &["pick", "place_on"]),
    ("libero_spatial/pick_up_the_black_bowl_next_to_the_plate_and_place_it_on_the_plate", &["pick", "place_on"]),
    ("libero_spatial/pick_up_the_black_bowl_next_to_the_ramekin_and_place_it_on_the_plate", &["pick", "place_on"]),
    ("libero_spatial/pick_up_the_black_bowl_on_the_cookie_box_and_place_it_on_the_plate", &["pick", "place_on"]),
    ("libero_spatial/pick_up_the_black_bowl_on_the_ramekin_and_place_it_on_the_plate", &["pick", "place_on"]),
    ("libero_spatial/pick_up_the_black_bowl_on_the_stove_and_place_it_on_the_plate", &["pick", "place_on"]),
    ("libero_spatial/pick_up_the_black_bowl_on_the_wooden_cabinet_and_place_it_on_the_plate", &["pick", "place_on"]),
];

fn libero_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/libero")
}

/// Every task file with its `(:language ...)`, sorted by path.
fn tasks() -> Vec<(String, String)> {
    let mut out = Vec::new();
    for suite in std::fs::read_dir(libero_dir()).expect("tests/libero") {
        let suite = suite.expect("entry").path();
        if !suite.is_dir() {
            continue;
        }
        for f in std::fs::read_dir(&suite).expect("suite") {
            let f = f.expect("entry").path();
            if f.extension().and_then(|e| e.to_str()) != Some("bddl") {
                continue;
            }
            let text = std::fs::read_to_string(&f).expect("bddl");
            let line = text
                .lines()
                .find(|l| l.contains("(:language"))
                .expect("a (:language ...) line");
            let lang = line
                .trim()
                .trim_start_matches("(:language")
                .trim()
                .trim_end_matches(')')
                .trim()
                .to_string();
            let key = format!(
                "{}/{}",
                suite
                    .file_name()
                    .and_then(|s| s.to_str())
                    .unwrap_or_default(),
                f.file_stem().and_then(|s| s.to_str()).unwrap_or_default()
            );
            out.push((key, lang));
        }
    }
    out.sort();
    out
}

#[test]
fn all_forty_lower_to_the_stated_ops() {
    let tasks = tasks();
    assert_eq!(tasks.len(), 40, "the 40 LIBERO task files");
    for (key, lang) in &tasks {
        let expected = EXPECTED
            .iter()
            .find(|(k, _)| k == key)
            .unwrap_or_else(|| panic!("no expectation for {key}"))
            .1;
        let r = run(lang);
        assert!(r.errors().is_empty(), "{key}: `{lang}`\n{}", r.rendered());
        assert!(
            r.diags.is_empty(),
            "{key}: `{lang}` has diagnostics\n{}",
            r.rendered()
        );
        assert_eq!(r.ops(), expected, "{key}: `{lang}`\n{}", r.summary());
    }
}

#[test]
fn snapshot_of_the_forty() {
    let mut out = String::new();
    for (key, lang) in tasks() {
        let r = run(&lang);
        out.push_str(&format!("{key}\n> {lang}\n"));
        for s in &r.steps {
            out.push_str(&format!("  {}\n", step(s)));
        }
    }
    insta::assert_snapshot!(out);
}

/// libero_spatial describes the bowl to pick by a relation to another object; that
/// description must stay on the picked object, not become a destination.
#[test]
fn spatial_descriptions_stay_on_the_picked_bowl() {
    for (key, lang) in tasks()
        .iter()
        .filter(|(k, _)| k.starts_with("libero_spatial/"))
    {
        let r = run(lang);
        let pick = &r.steps[0];
        let ArgValue::Np {
            np: NounPhrase::Description(d),
            ..
        } = &pick.args[0].value
        else {
            panic!("{key}: pick object is not a description: {}", step(pick));
        };
        assert!(
            d.words.iter().any(|w| w.text == "bowl"),
            "{key}: {}",
            step(pick)
        );
        let expected = ["between", "from", "next_to", "in", "on"]
            .into_iter()
            .find(|rel| key.contains(&format!("_{rel}_")))
            .unwrap_or_else(|| panic!("{key}: no relation in the name"));
        let rel = d.relatives.first().map(|c| c.relation.as_str());
        assert_eq!(
            rel,
            Some(expected),
            "{key}: {}",
            np(&NounPhrase::Description(d.clone()))
        );
        // "place it on the plate": the second step's object is the pronoun.
        let ArgValue::Np {
            np: NounPhrase::Pronoun { word, .. },
            ..
        } = &r.steps[1].args[0].value
        else {
            panic!("{key}: place object is not `it`");
        };
        assert_eq!(word.text, "it");
    }
}
