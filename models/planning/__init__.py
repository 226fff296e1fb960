"""Planning what to do: the clearing planner (candidates, ranking, the thesis reference), the plan
ladder, task allocation between the arms, the wire grasp and the wire-move geometry, and the
clearability bound. Imports `models.geometry` and `models.wire`; never placo (`models.motion`)."""
