//! Grounding: noun phrases of draft steps to scene entities and regions.
