//! The navigator: mission executor and guidance (turns items into control setpoints).
