# Interoperability with independent implementations (Node.js readers from the npm registry).
add_subdirectory(mcap)
