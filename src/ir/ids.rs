//! Typed `Copy` indices into the IR's arenas, handed out in source order.

macro_rules! id_type {
    ($(#[$doc:meta])* $name:ident) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, serde::Serialize)]
        pub struct $name(pub u32);

        impl $name {
            /// The index into the owning arena.
            pub fn index(self) -> usize {
                self.0 as usize
            }

            /// The id of the `i`-th element of the owning arena.
            pub fn from_index(i: usize) -> Self {
                Self(u32::try_from(i).unwrap_or(u32::MAX))
            }
        }
    };
}

id_type!(
    /// A node of [`crate::ir::Formulas`].
    FormulaId
);
id_type!(
    /// An atomic proposition of [`crate::ir::Formulas`].
    AtomId
);
id_type!(
    /// A region of [`crate::ir::Mission::regions`].
    RegionId
);
id_type!(
    /// An explorer of [`crate::ir::Mission::explorers`].
    ExplorerId
);
id_type!(
    /// An explorer model of [`crate::ir::Mission::models`].
    ModelId
);
id_type!(
    /// A plain signal of [`crate::ir::Mission::signals`].
    SignalId
);
id_type!(
    /// A named spec of [`crate::ir::Mission::specs`].
    SpecId
);
