# State feedback: measured q, true qdot (docs/model.md §4). The differentiator settings are unused.
feedback: state
L: 1000.0
lambdas: [1.1, 1.5, 2.0]
discretization: taylor
