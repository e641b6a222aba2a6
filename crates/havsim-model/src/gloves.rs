//! The gloves built into havsim: one table drives parsing ([`crate::Glove::resolve`]), the
//! default glove list ([`default_gloves`]) and help text ([`builtin_glove_names`]).

/// A glove built into havsim: its name, a one-line summary and its embedded glove file.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BuiltinGlove {
    /// The name users type (`--glove NAME`, `gloves = [...]`), equal to the file's `[glove] name`.
    pub name: &'static str,
    /// One line for help and listings.
    pub summary: &'static str,
    /// The glove file (TOML), as embedded.
    pub toml: &'static str,
}

/// Every built-in glove, in the order listings and the default glove list use.
pub const BUILTIN_GLOVES: &[BuiltinGlove] = &[
    BuiltinGlove {
        name: "air-bladder",
        summary: "Air-bladder glove (Dong et al., via Sabu et al. 2022 Table 2)",
        toml: include_str!("../data/gloves/air-bladder.toml"),
    },
    BuiltinGlove {
        name: "gel-filled",
        summary: "Gel-filled glove (Dong et al., via Sabu et al. 2022 Table 2)",
        toml: include_str!("../data/gloves/gel-filled.toml"),
    },
];

/// The name that means no glove.
pub const BARE: &str = "bare";

/// The built-in glove called `name`, if any.
pub fn builtin_glove(name: &str) -> Option<&'static BuiltinGlove> {
    BUILTIN_GLOVES.iter().find(|g| g.name == name)
}

/// What a job runs when the user names no glove: the bare hand and every built-in glove.
pub fn default_gloves() -> Vec<&'static str> {
    std::iter::once(BARE)
        .chain(BUILTIN_GLOVES.iter().map(|g| g.name))
        .collect()
}

/// The built-in glove names, comma-separated (for help and messages): `air-bladder, gel-filled`.
pub fn builtin_glove_names() -> String {
    BUILTIN_GLOVES
        .iter()
        .map(|g| g.name)
        .collect::<Vec<_>>()
        .join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Glove;

    #[test]
    fn every_builtin_glove_parses_under_its_name_and_summary() {
        for g in BUILTIN_GLOVES {
            let parsed = Glove::parse(g.toml, g.name).unwrap();
            assert_eq!(parsed.name, g.name);
            assert_eq!(parsed.description, g.summary);
        }
        assert_eq!(default_gloves(), ["bare", "air-bladder", "gel-filled"]);
        assert_eq!(builtin_glove_names(), "air-bladder, gel-filled");
    }
}
