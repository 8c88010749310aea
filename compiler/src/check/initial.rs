//! The state a plan starts from: the scene's init atoms, `HandEmpty()` (unless the scene
//! states `Holding(x)`), and the defaults of
//! [`DEFAULT_FACTS`] for what the scene leaves unsaid, reported in one `N0401` note.

use super::model::{State, TypesOf};
use crate::diag::{Code, Diagnostic};
use crate::scene::{Atom, Scene};

/// Facts assumed when the scene states neither them nor their opposites (not for an
/// entity whose own regions have the type: their state is the regions'):
/// `(type, predicate, predicates that, if stated, cancel the default)`.
pub const DEFAULT_FACTS: &[(&str, &str, &[&str])] = &[
    ("Openable", "Close", &["Open", "Close"]),
    ("Switchable", "Turnoff", &["Turnon", "Turnoff"]),
];

/// The fact about the hand at the start of an episode, unless the scene states that the
/// hand holds something ([`HOLDING`]).
pub const HAND_EMPTY: &str = "HandEmpty";

pub use crate::scene::model::HOLDING;

/// A scene's initial symbolic state and the note on the atoms assumed in it, computed once
/// per scene.
#[derive(Clone, Debug, Default)]
pub struct Initial {
    pub state: std::sync::Arc<State>,
    /// The `N0401` note that says which atoms were assumed (none when nothing was).
    pub note: Option<Diagnostic>,
}

impl Initial {
    pub fn of(scene: &Scene, types_of: TypesOf) -> Initial {
        let (state, assumed) = initial_state(scene, types_of);
        let note = (!assumed.is_empty()).then(|| {
            let list: Vec<String> = assumed.iter().map(Atom::to_string).collect();
            Diagnostic::new(Code::AssumedInitialState, format!("assuming {} (the scene does not say)", list.join(", ")))
                .with_note("LIBERO's articulated fixtures start closed and switched off unless the task file's init says otherwise")
        });
        Initial {
            state: std::sync::Arc::new(state),
            note,
        }
    }
}

/// The initial symbolic state of a scene, and the atoms that were assumed.
pub fn initial_state(scene: &Scene, types_of: TypesOf) -> (State, Vec<Atom>) {
    let mut state: State = scene.init.iter().cloned().collect();
    if !scene.init.iter().any(|a| a.pred == HOLDING) {
        state.insert(Atom::new(HAND_EMPTY, Vec::<String>::new()));
    }
    let mut assumed = Vec::new();
    let names = scene
        .entities()
        .map(|e| e.name.clone())
        .chain(scene.regions.iter().map(|r| r.name.clone()));
    for name in names {
        let types = types_of(&name);
        for (ty, pred, cancel) in DEFAULT_FACTS {
            if !types.iter().any(|t| t == ty) {
                continue;
            }
            // An entity whose regions carry the state (a cabinet's drawers) has none itself.
            if scene
                .regions_of(&name)
                .any(|r| types_of(&r.name).iter().any(|t| t == ty))
            {
                continue;
            }
            let stated = scene.init.iter().any(|a| {
                a.args.len() == 1 && a.args[0] == name && cancel.contains(&a.pred.as_str())
            });
            if !stated {
                let atom = Atom::new(*pred, [name.clone()]);
                if state.insert(atom.clone()) {
                    assumed.push(atom);
                }
            }
        }
    }
    (state, assumed)
}
