// placeholder: replaced by the kinematic plant
