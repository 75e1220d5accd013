# Interoperability with independent implementations (Node.js readers from the npm registry).
add_subdirectory(mcap)
add_subdirectory(bridge)  # the Foxglove bridge against a real client (Node.js, npm)
