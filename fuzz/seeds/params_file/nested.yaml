cdpm:
  cdpm_plant:
    ros__parameters:
      ticks: 200
      rail_model: ideal
      flags: [true, false]
