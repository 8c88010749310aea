//! The registry of stable diagnostic codes.
//!
//! Ranges (a phase adds its codes inside its own range, never reuses a retired one):
//! - `E00xx` command line, files and I/O
//! - `E01xx` instruction lexing and parsing          `W01xx` warnings, `N01xx` notes of the same phase
//! - `E02xx` grounding noun phrases in a scene        `W02xx`, `N02xx` inference notes
//! - `E03xx` typing and affordances of arguments      `N03xx` scene-template inferences
//! - `E04xx` symbolic execution (VAL-style checking)  `N04xx` inserted steps
//! - `E05xx` plan IR documents and external plans
//! - `E06xx` scene import (BDDL and .nsv scenes)      `W06xx`
//! - `E07xx` `.nsv` syntax                            `W07xx`
//! - `E08xx` `.nsv` declarations (stdlib, plans, tests)
//! - `E09xx` runtime: simulator, policies, checkpoints, demonstrations
//!
//! `CODES.md` in this crate is generated from this table (`nsvlac explain --list --markdown`)
//! and a test keeps it current.

use serde::{Serialize, Serializer};

/// How bad a diagnostic is; every code has one.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Severity {
    Error,
    Warning,
    /// Information the user should see, e.g. a slot the compiler inferred from the scene.
    Note,
}

macro_rules! codes {
    ($( $(#[$doc:meta])* $name:ident = ($code:literal, $sev:ident, $summary:literal); )*) => {
        /// A stable diagnostic code.
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        #[allow(non_camel_case_types)]
        pub enum Code { $( $(#[$doc])* $name, )* }

        impl Code {
            pub const ALL: &'static [Code] = &[ $( Code::$name, )* ];
            /// The code as printed, e.g. `E0201`.
            pub fn as_str(self) -> &'static str { match self { $( Code::$name => $code, )* } }
            /// One line describing what the code means.
            pub fn summary(self) -> &'static str { match self { $( Code::$name => $summary, )* } }
            pub fn default_severity(self) -> Severity { match self { $( Code::$name => Severity::$sev, )* } }
            pub fn parse(s: &str) -> Option<Code> {
                let s = s.trim();
                Code::ALL.iter().copied().find(|c| c.as_str().eq_ignore_ascii_case(s))
            }
        }
    };
}

codes! {
    // ---- E00xx: command line and I/O -------------------------------------------------
    IoRead = ("E0001", Error, "a file could not be read");
    IoWrite = ("E0002", Error, "a file could not be written");
    Usage = ("E0003", Error, "the command line is inconsistent");
    /// A file's bytes are not UTF-8 (bad input, exit 1, unlike an unreadable file).
    NotUtf8 = ("E0004", Error, "a file is not UTF-8 text");
    Internal = ("E0099", Error, "internal compiler error (a bug in nsvla)");

    // ---- E05xx: plan IR documents and external plans --------------------------------
    /// A plan file is not valid JSON.
    MalformedJson = ("E0501", Error, "the plan file is not valid JSON");
    /// A plan file violates the plan IR's JSON Schema.
    SchemaViolation = ("E0502", Error, "the plan violates the plan IR schema");
    /// A plan document declares a version this compiler does not read.
    UnsupportedVersion = ("E0503", Error, "unsupported plan IR version");
    /// A plan document names a scene other than the one it is checked against.
    SceneMismatch = ("W0501", Warning, "the plan was made for another scene");

    // ---- E04xx: symbolic execution -------------------------------------------------------
    /// A step's precondition does not hold in the state the previous steps leave.
    UnmetPrecondition = ("E0401", Error, "a step's precondition does not hold when it is reached");
    /// A step names a primitive the vocabulary does not declare.
    UnknownPrimitive = ("E0402", Error, "unknown primitive");
    /// A step leaves a parameter of its primitive unbound, or binds one it does not have.
    BadStepArguments = ("E0403", Error, "a step's arguments do not match its primitive's parameters");
    /// The plan runs, but the task's goal does not hold at its end (VAL: goal not satisfied).
    GoalNotSatisfied = ("E0404", Error, "the plan does not achieve the task's goal");
    /// The task file demands goal atoms the instruction does not mention.
    SceneGoalNotInInstruction = ("W0401", Warning, "the task file's goal has atoms the instruction does not mention");
    /// The plan's goal contradicts the task file's goal.
    GoalDiffersFromScene = ("W0402", Warning, "the instruction's goal differs from the task file's goal");
    /// A step's effects change nothing (e.g. putting an object where it already is).
    StepWithoutEffect = ("W0403", Warning, "a step changes nothing");
    /// A step's goal already holds when it is reached ("close the microwave" when it is
    /// closed): the step is left out of the plan, its goal atoms stay in the plan's goal.
    GoalAlreadyHolds = ("W0404", Warning, "a step's goal already holds: the step is skipped");
    /// Initial facts the scene leaves unstated were assumed (drawers closed, stove off).
    AssumedInitialState = ("N0401", Note, "initial facts the scene does not state were assumed");
    /// The compiler inserted a step (flagged `inserted` in the IR).
    InsertedStep = ("N0402", Note, "the compiler inserted a step");
    /// A step that may be one of several primitives ("press the button": the lamp's
    /// `turn_on` or `turn_off`) is the one the state allows when it is reached.
    AlternativeChosen = ("N0403", Note, "the state decided which primitive a step is");
    /// Several of a step's alternatives can run when it is reached: the state does not decide.
    AlternativesUndecided = ("E0405", Error, "the state does not decide which primitive a step is");
    // ---- E01xx: instruction lexing, parsing and lowering (instr) ---------------------
    UnknownVerb = ("E0101", Error, "a clause starts with a word that is not a verb of the lexicon");
    NoVerb = ("E0102", Error, "a clause has no action verb");
    EmptyInstruction = ("E0103", Error, "the instruction has no words that ask for an action");
    UnexpectedWords = ("E0104", Error, "words the clause grammar cannot place");
    DanglingPreposition = ("E0105", Error, "a preposition has no noun phrase after it");
    IncompleteNounPhrase = ("E0106", Error, "a determiner, quantifier or number has no noun after it");
    NegatedAction = ("E0107", Error, "negated actions ('do not ...') are not supported");
    ConditionalAction = ("E0108", Error, "conditions ('if ...', 'when ...') are not supported");
    DanglingConnective = ("E0109", Error, "a connective ('and', 'then', 'after') has no action after it");
    NoFrame = ("E0110", Error, "no lexicon frame matches the verb and its complements");
    Alternatives = ("E0111", Error, "alternatives ('or') are not supported");
    InstructionTooLong = ("E0112", Error, "the instruction has too many words");
    FrameUnknownPrimitive = ("E0113", Error, "a lexicon frame names a primitive or parameter the vocabulary does not declare");
    IgnoredCharacter = ("W0101", Warning, "characters that carry no meaning were ignored");
    IgnoredParticle = ("W0102", Warning, "a particle the verb does not use was ignored");
    /// "let's heat the bowl up. put it on the stove": a proposal before the request whose
    /// verb the lexicon does not know says what the request is for; it asks for no step.
    ProposalAsPurpose = ("W0104", Warning, "a \"let's\" sentence with an unknown verb was read as what the rest is for");
    /// A prohibition ("don't touch the plate") next to what to do instead: it asks for no
    /// step, so it is left out, and the plan does only what the rest asks.
    ProhibitionLeftOut = ("W0103", Warning, "a prohibition next to an action asks for no step and was left out");
    ContextSentence = ("N0101", Note, "a leading sentence without an action was read as context");
    /// Two verbs coordinated over one object name the same primitive ("grab and raise the
    /// cube"): one step.
    OneActionTwoVerbs = ("N0102", Note, "two coordinated verbs name one action: one step");
    /// An approach verb ("head over to the cube", "reach for the cube") asks for no step;
    /// what it names is remembered for the pronouns after it.
    ApproachOnly = ("N0103", Note, "an approach verb asks for no step of its own");
    /// A purpose clause ("so the lamp comes on", "to turn it off", "until it drops into
    /// the drawer") decided, confirmed or completed the step before it, or became a step.
    PurposeRead = ("N0104", Note, "a purpose clause decided or completed the step before it");
    /// A clause closed by "first" ("..., but open the drawer first") was moved before the
    /// clauses said before it.
    DoneFirst = ("N0105", Note, "a clause said to come first was moved before the ones said before it");
    /// A sentence after the request repeats a phrase of it word for word ("put it in the
    /// cabinet. not the drawer, the cabinet."): it asks for nothing more.
    Restated = ("N0106", Note, "a sentence repeats a phrase said before: nothing more to do");
    /// A sentence without a verb that names an object and where it goes ("white mug on
    /// the left plate, please") is read as a request, like "i need the white mug on the
    /// left plate".
    ImpliedRequest = ("N0107", Note, "a sentence without a verb was read as a request to put something somewhere");
    /// A clause whose subject is the speaker ("open the drawer so i can put the bowl in
    /// it") says what the speaker will do: it asks for no step.
    SpeakerClause = ("N0108", Note, "a clause about what the speaker will do asks for no step");
    /// An ordered list after a clause ("the dairy goes in the basket: first the cream
    /// cheese box, then the butter") names the clause's objects: the clause is done for
    /// each, in order, in place of the object it said.
    ListedObjects = ("N0109", Note, "an ordered list after a clause names its objects: one step each");

    // ---- E02xx: grounding noun phrases in a scene -------------------------------------
    /// A noun phrase fits more than one thing in the scene.
    GroundAmbiguous = ("E0201", Error, "a noun phrase could mean more than one thing in the scene");
    /// Nothing in the scene fits a noun phrase.
    GroundNoMatch = ("E0202", Error, "nothing in the scene fits the noun phrase");
    /// A pronoun or ellipsis has nothing earlier in the instruction to refer to.
    GroundNoAntecedent = ("E0203", Error, "a pronoun has nothing to refer to");
    /// "both", "two", "all": the scene holds a different number of fitting things.
    GroundCount = ("E0204", Error, "the number of things a noun phrase asks for does not match the scene");
    /// A relative description uses a relation grounding cannot evaluate.
    GroundRelation = ("E0205", Error, "a relation in a description cannot be evaluated in this scene");
    /// Two arguments of one step are plural: it is not clear how to distribute the step.
    GroundTwoPlurals = ("E0206", Error, "more than one argument of a step refers to several things");
    /// The last noun of a phrase is not what a candidate is: "the butter knife" is a knife,
    /// not the butter its modifier names.
    GroundForeignHead = ("E0207", Error, "the head noun of a noun phrase names nothing in the scene");
    /// A word of a noun phrase describes none of the candidates and was ignored.
    GroundIgnoredWord = ("W0201", Warning, "a word of a noun phrase does not describe the thing it grounds to");
    /// A word of a noun phrase was read as a near spelling of an attribute of the thing it
    /// grounds to ("yelow" as "yellow").
    GroundMisspelt = ("W0204", Warning, "a word of a noun phrase was read as a near spelling of an attribute");
    /// A word no declaration knows, in a noun phrase nothing fits as written, was read as
    /// the one noun of the scene it is a near spelling of ("buter" as "butter").
    GroundMisspeltNoun = ("W0205", Warning, "a word of a noun phrase was read as a near spelling of a noun");
    /// A category unknown to stdlib was grounded by the words of its own name.
    GroundUnknownCategory = ("N0201", Note, "a category stdlib does not know was grounded by the words of its name");
    /// A preference decided between candidates that all fit the words.
    GroundPreferred = ("N0202", Note, "grounding preferred one of several fitting candidates");
    /// The semantic route grounded a noun phrase nothing fit by its words (with the score).
    SemanticNounPhrase = ("W0202", Warning, "the semantic route assumed what a noun phrase refers to");
    /// The semantic route read a word the lexicon does not have as a verb of a class.
    SemanticVerb = ("W0203", Warning, "the semantic route assumed what an unknown verb means");
    /// The route could have addressed an error, but it is off (no sentence encoder).
    SemanticOff = ("N0203", Note, "the semantic route is off");
    /// A control ("the button") filled a slot for the device it drives (its category's
    /// `drives`): the step acts on the device.
    ControlStandsForDevice = ("N0204", Note, "a control stands for the device it drives");
    /// A part named for its whole ("the drawer handle", "its door", "the door of the
    /// cabinet") that nothing in the scene is: the step acts on the whole.
    PartForWhole = ("N0205", Note, "a part of a thing stands for the thing");
    /// A step over a group that uses up what it needs ("take A and B", the hand) was
    /// interleaved with the next step over the same group: pick A, place A, pick B, place B.
    OneAtATime = ("N0206", Note, "things taken together are carried one at a time");
    /// A demonstrative ("that compartment") whose words ground nothing as written was read
    /// as the last thing mentioned that they fit, or that a noun with the same head named.
    DemonstrativeBack = ("N0207", Note, "a demonstrative was read as a thing mentioned before");
    /// Several things fit a noun phrase whose step needs its object held ("release the
    /// block"): the one in the hand was meant.
    HeldOneMeant = ("N0208", Note, "of several things that fit, the one in the hand was meant");

    // ---- E03xx: typing and affordances ------------------------------------------------
    /// An argument lacks the affordance its parameter needs.
    TypeMismatch = ("E0301", Error, "an argument lacks the affordance type its parameter needs");
    /// A slot the sentence left empty cannot be filled from the scene: nothing fits.
    TemplateNone = ("E0302", Error, "a slot the instruction left empty cannot be filled: nothing in the scene fits");
    /// A slot the sentence left empty cannot be filled from the scene: several things fit.
    TemplateAmbiguous = ("E0303", Error, "a slot the instruction left empty could be filled by several things");
    /// A draft step names a primitive or a parameter the vocabulary does not have.
    TypeUnknownSlot = ("E0304", Error, "a step uses a primitive or parameter the vocabulary does not declare");
    /// A keyword parameter got a noun phrase, or an object parameter a keyword.
    TypeKeyword = ("E0305", Error, "a keyword parameter got a noun phrase, or the other way round");
    /// No scene region realises "<relation> <reference>".
    TemplateNoRegion = ("E0306", Error, "no region of the scene realises the spatial relation");
    /// A slot the sentence left empty was filled from the scene.
    TemplateFilled = ("N0301", Note, "a slot the instruction left empty was filled from the scene");

    // ---- E06xx: scene import (BDDL) ---------------------------------------------------
    /// A `(` is never closed.
    BddlUnclosedParen = ("E0601", Error, "unbalanced parentheses: a `(` is never closed");
    /// A `)` closes nothing.
    BddlUnexpectedParen = ("E0602", Error, "unbalanced parentheses: a `)` closes nothing");
    /// The file is not a `(define (problem ...) ...)`.
    BddlNotProblem = ("E0603", Error, "the file is not a BDDL problem `(define (problem NAME) ...)`");
    /// A section every task file needs is missing.
    BddlMissingSection = ("E0604", Error, "a required BDDL section is missing");
    /// A goal atom names an object or region that is not declared.
    BddlUndeclaredInGoal = ("E0605", Error, "a goal atom names an object or region that is not declared");
    /// An atom uses a predicate BDDL (LIBERO) does not define.
    BddlUnknownPredicate = ("E0606", Error, "unknown predicate");
    /// A number in `:ranges` or `:yaw_rotation` is not a finite decimal number.
    BddlBadNumber = ("E0607", Error, "a number is malformed or not finite");
    /// Two declarations share a name.
    BddlDuplicate = ("E0608", Error, "a name is declared twice");
    /// An entry of a section does not have the shape BDDL requires.
    BddlMalformed = ("E0609", Error, "an entry of a BDDL section is malformed");
    /// An atom has the wrong number of arguments for its predicate.
    BddlArity = ("E0610", Error, "an atom has the wrong number of arguments");
    /// Lists nested deeper than the reader's limit (`sexpr::MAX_DEPTH`); the list is skipped.
    BddlNestingTooDeep = ("E0611", Error, "lists are nested too deeply");
    /// A section BDDL (LIBERO) does not define; it is skipped.
    BddlUnknownSection = ("W0601", Warning, "unknown BDDL section (skipped)");
    /// An init atom names an undeclared object or region; it is dropped, as LIBERO does.
    BddlUndeclaredInInit = ("W0602", Warning, "an init atom names an undeclared object or region (dropped)");
    /// A region's `:target` is not declared; the region is dropped.
    BddlUndeclaredTarget = ("W0603", Warning, "a region targets an undeclared object or fixture (dropped)");
    /// An `:obj_of_interest` entry is not declared.
    BddlUndeclaredInterest = ("W0604", Warning, "an object of interest is not declared");
    /// The task has no `(:language ...)`.
    BddlNoLanguage = ("W0605", Warning, "the task file has no `(:language ...)` instruction");
    /// Content the importer does not use was ignored (extra yaw ranges, unknown region keys).
    BddlIgnored = ("W0606", Warning, "part of a BDDL entry is not used and was ignored");
    /// A section appears twice; its entries are merged.
    BddlDuplicateSection = ("W0607", Warning, "a BDDL section appears twice (entries merged)");

    // ---- E07xx / W07xx: .nsv syntax ---------------------------------------------------
    NsvUnclosedDelimiter = ("E0701", Error, "a `(` or `{` is never closed");
    NsvUnmatchedDelimiter = ("E0702", Error, "a `)` or `}` has no matching opening bracket");
    NsvUnexpectedChar = ("E0703", Error, "characters that are not part of the .nsv language");
    NsvUnterminatedString = ("E0704", Error, "a string has no closing quote on its line");
    NsvUnknownEscape = ("E0705", Error, "a string contains an unknown escape sequence");
    NsvExpectedStatement = ("E0706", Error, "a statement must start with a name, on its own line");
    NsvExpectedStatementEnd = ("E0707", Error, "a statement with a block must end after its `}`");
    NsvNestingTooDeep = ("E0708", Error, "brackets are nested too deeply");
    /// `,`, `=`, `|` or `->` right before a `;`: written on its own line (as the
    /// formatter writes every statement) it would continue into the next statement.
    NsvDanglingContinuation = ("E0709", Error, "a statement ends in a continuation token (`,`, `=`, `->`, a pipe) before a `;`");
    NsvDanglingDoc = ("W0701", Warning, "a doc comment is not followed by a declaration");

    // ---- E08xx: .nsv declarations -----------------------------------------------------
    NsvUnknownKeyword = ("E0801", Error, "a statement starts with a keyword that is not valid here");
    NsvDuplicate = ("E0802", Error, "a name is declared twice");
    NsvUnknownType = ("E0803", Error, "an affordance type that is not declared");
    NsvUnknownPredicate = ("E0804", Error, "a predicate that is not declared");
    NsvArity = ("E0805", Error, "a predicate or primitive is given the wrong number of arguments");
    NsvUnknownTerm = ("E0806", Error, "a term of a literal is neither a parameter, `_` nor a constant");
    NsvWhenUnknownParam = ("E0807", Error, "`when` names a parameter the primitive does not have");
    NsvFrameItem = ("E0808", Error, "a frame item is neither a parameter of the primitive nor a word class");
    NsvMalformed = ("E0809", Error, "a statement does not have the structure its keyword requires");
    NsvUnknownPrimitive = ("E0810", Error, "a primitive that is not declared");
    NsvUnknownCategory = ("E0811", Error, "an object category that is not declared");
    NsvUnknownSceneName = ("E0812", Error, "a name that is not an entity or region of the scene");
    NsvUnknownPlan = ("E0813", Error, "a plan that is not declared in the file");
    NsvUnknownParam = ("E0814", Error, "an argument names a parameter the primitive does not have");
    NsvUnknownCode = ("E0815", Error, "a test expects a diagnostic code that does not exist");
    NsvTestAction = ("E0816", Error, "a test needs exactly one `compile` or `check` action");
    NsvUnknownWordClass = ("E0817", Error, "a word class that is not declared in the lexicon");
    NsvUnknownScene = ("E0818", Error, "a scene that is not declared above");
    NsvBadKeyword = ("E0819", Error, "a keyword argument outside the parameter's closed class");
    NsvCategoryKind = ("E0820", Error, "a fixture declared with an object category, or an object with a fixture category");
    /// A plan unit test (`test "..." { ... }`) failed: an expectation does not hold.
    NsvTestFailed = ("E0821", Error, "a plan test's expectation does not hold");

    // ---- E09xx: runtime (E0900-E0949: simulator, expert, episodes, demonstrations) ------
    /// A scene entity's category is not in stdlib/objects.json; it is simulated as a box.
    SimUnknownCategory = ("W0901", Warning, "unknown object category: simulated as a generic box");
    /// NaN, infinite or runaway state in the physics: the episode is stopped.
    SimUnstable = ("E0902", Error, "the simulation became numerically unstable");
    /// Rejection sampling could not place an entity without interpenetration.
    SimPlacement = ("E0903", Error, "an entity could not be placed without interpenetration");
    /// The scene lacks what the simulator needs (a table or floor, a region's target...).
    SimScene = ("E0904", Error, "the scene cannot be simulated");
    /// A plan step names an operation or argument the runtime cannot execute.
    SimPlanStep = ("E0905", Error, "a plan step cannot be executed by the runtime");
    /// A demonstration file or directory is malformed.
    DemoFormat = ("E0906", Error, "a demonstration file is malformed");
    /// An init atom of the scene cannot be realised (e.g. an unknown region); it is ignored.
    SimInitAtom = ("W0907", Warning, "an initial atom of the scene could not be realised");
    /// A goal atom the simulator cannot evaluate geometrically.
    SimPredicate = ("W0908", Warning, "a goal atom cannot be evaluated by the simulator");

    // ---- E095x-E096x: learned policy, training and evaluation (runtime::policy, train, eval)
    CheckpointRead = ("E0950", Error, "a policy checkpoint could not be read (missing directory or file)");
    CheckpointCorrupt = ("E0951", Error, "a policy checkpoint is corrupt (unparsable config or weights)");
    CheckpointMismatch = ("E0952", Error, "a policy checkpoint does not match its configuration, its data or this build");
    DemosInvalid = ("E0953", Error, "a demonstration file is malformed");
    DemosMissing = ("E0954", Error, "no usable demonstrations were found");
    TrainConfig = ("E0955", Error, "the training or evaluation configuration is invalid");
    TrainDiverged = ("E0956", Error, "training diverged (a loss became non-finite)");
    UnseenPrimitive = ("W0957", Warning, "the plan uses a primitive the policy was not trained on");
    EvalSuite = ("E0958", Error, "an evaluation suite could not be loaded or compiled");
    /// A checkpoint or demonstration directory is a set of files with a `MANIFEST` written
    /// last (`nsvla_support::unit`); a file it names is missing or has other bytes.
    SetIncomplete = ("E0959", Error, "a checkpoint or demonstration set is incomplete: a file is missing or differs from its MANIFEST");
    /// `train`, `finetune` or `demos` without `--resume` into a directory holding a run.
    OutputExists = ("E0960", Error, "the output directory already holds a run or a demonstration set (pass --force to replace it)");
    /// `eval --perturb`: an unknown kind, a level out of range, or a task the instruction
    /// rewrites file has no rewrite of at the requested level.
    EvalPerturb = ("E0961", Error, "a robustness perturbation is unknown or malformed, or has no data for a task");
}

impl std::fmt::Display for Code {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

impl Serialize for Code {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.as_str())
    }
}

/// The code table as Markdown (the content of `compiler/CODES.md`).
pub fn markdown_table() -> String {
    let mut out = String::from(
        "# Diagnostic codes\n\nGenerated by `nsvlac explain --list --markdown`; do not edit by hand.\n\n| code | severity | meaning |\n|---|---|---|\n",
    );
    for c in Code::ALL {
        let sev = match c.default_severity() {
            Severity::Error => "error",
            Severity::Warning => "warning",
            Severity::Note => "note",
        };
        out.push_str(&format!("| {} | {} | {} |\n", c.as_str(), sev, c.summary()));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    #[test]
    fn codes_are_unique_and_well_formed() {
        let mut seen = std::collections::BTreeSet::new();
        for c in Code::ALL {
            let s = c.as_str();
            assert!(seen.insert(s), "duplicate code {s}");
            assert_eq!(s.len(), 5, "{s}");
            let letter = s.as_bytes()[0];
            let expected = match c.default_severity() {
                Severity::Error => b'E',
                Severity::Warning => b'W',
                Severity::Note => b'N',
            };
            assert_eq!(letter, expected, "{s}: letter does not match severity");
            assert!(s[1..].bytes().all(|b| b.is_ascii_digit()), "{s}");
        }
    }
}
