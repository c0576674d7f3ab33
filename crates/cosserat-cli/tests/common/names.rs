//! The built-in scenes' names (shared by the test binaries that run them and the one that
//! checks the registry).

/// The built-in scenes' names, in `cosserat scenes` order (numbers 1, 2, …).
pub const BUILTIN_SCENES: [&str; 25] = [
    "stretch-release",
    "gravity-sag-a",
    "gravity-sag-b",
    "fig8",
    "curtain",
    "corner-hang",
    "flag",
    "free-fall",
    "hole",
    "shake",
    "ss-plate",
    "prestretch",
    "curtain-cotton",
    "flag-polyester",
    "drape-sphere",
    "tablecloth",
    "cusick",
    "pile",
    "twist",
    "curtain-push",
    "throw",
    "cusick-irregular",
    "wrinkle-stretch",
    "wrinkle-shear",
    "corner-hang-denim",
];

/// The built-in static wrinkling scenes (one static solve each, seconds to a minute): their
/// test is `the_wrinkle_scenes_wrinkle` (tests/run.rs), at a coarser mesh.
#[allow(dead_code)]
pub const STATIC_SCENES: [&str; 2] = ["wrinkle-stretch", "wrinkle-shear"];

/// The built-in contact scenes (colliders and self-contact), which need the contact solver to
/// run as meant.
#[allow(dead_code)]
pub const CONTACT_SCENES: [&str; 8] = [
    "drape-sphere",
    "tablecloth",
    "cusick",
    "pile",
    "twist",
    "curtain-push",
    "throw",
    "cusick-irregular",
];
