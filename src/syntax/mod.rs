//! Parsing: mission text to AST (pest grammar in `grammar/mission.pest`).
