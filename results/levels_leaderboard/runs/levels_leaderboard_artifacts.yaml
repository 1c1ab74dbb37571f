SwingingGateAgile-v1:
  hympc-nn@0: runs/distill/20261218-032735_level1_s0/policy.pt
  hympc-nn@1: runs/distill/20261218-032709_level1_s1/policy.pt
  hympc-nn@2: runs/distill/20261218-040232_level1_s2/policy.pt
  ppo@0: runs/bench/20261218-032815_level1-ppo_s0/model.zip
  ppo@1: runs/bench/20261218-040330_level1-ppo_s1/model.zip
  ppo@2: runs/bench/20261218-040745_level1-ppo_s2/model.zip
  ppo@3: runs/bench/20261218-043752_level1-ppo_s3/model.zip
  ppo@4: runs/bench/20261218-044153_level1-ppo_s4/model.zip
  sac@0: runs/bench/20261218-050534_level1-sac_s0/model.zip
  sac@1: runs/bench/20261218-050846_level1-sac_s1/model.zip
  sac@2: runs/bench/20261218-052635_level1-sac_s2/model.zip
SwingingGateUnknown-v1:
  hympc-nn@0: runs/distill/20261218-060534_level2_s0/policy.pt
  hympc-nn@1: runs/distill/20261218-063029_level2_s1/policy.pt
  hympc-nn@2: runs/distill/20261218-063832_level2_s2/policy.pt
  ppo@0: runs/bench/20261218-063233_level2-ppo_s0/model.zip
  ppo@1: runs/bench/20261218-063924_level2-ppo_s1/model.zip
  ppo@2: runs/bench/20261218-071512_level2-ppo_s2/model.zip
  ppo@3: runs/bench/20261218-071950_level2-ppo_s3/model.zip
  ppo@4: runs/bench/20261218-074231_level2-ppo_s4/model.zip
  sac@0: runs/bench/20261218-074721_level2-sac_s0/model.zip
  sac@1: runs/bench/20261218-080927_level2-sac_s1/model.zip
  sac@2: runs/bench/20261218-081020_level2-sac_s2/model.zip
SwingingGateCourse-v1:
  hympc-nn@0: runs/distill/20261218-090103_level3_s0/policy.pt
  hympc-nn@1: runs/distill/20261218-090150_level3_s1/policy.pt
  hympc-nn@2: runs/distill/20261218-092048_level3_s2/policy.pt
  ppo@0: runs/bench/20261218-090527_level3-ppo_s0/model.zip
  ppo@1: runs/bench/20261218-092134_level3-ppo_s1/model.zip
  ppo@2: runs/bench/20261218-092508_level3-ppo_s2/model.zip
  ppo@3: runs/bench/20261218-092838_level3-ppo_s3/model.zip
  ppo@4: runs/bench/20261218-102616_level3-ppo_s4/model.zip
  sac@0: runs/bench/20261218-104953_level3-sac_s0/model.zip
  sac@1: runs/bench/20261218-110454_level3-sac_s1/model.zip
  sac@2: runs/bench/20261218-111818_level3-sac_s2/model.zip
SwingingGateWindy-v1:
  hympc-nn@0: runs/distill/20261218-121439_level4_s0/policy.pt
  hympc-nn@1: runs/distill/20261218-122604_level4_s1/policy.pt
  hympc-nn@2: runs/distill/20261218-123913_level4_s2/policy.pt
  ppo@0: runs/bench/20261218-122657_level4-ppo_s0/model.zip
  ppo@1: runs/bench/20261218-124007_level4-ppo_s1/model.zip
  ppo@2: runs/bench/20261218-125737_level4-ppo_s2/model.zip
  ppo@3: runs/bench/20261218-130937_level4-ppo_s3/model.zip
  ppo@4: runs/bench/20261218-132626_level4-ppo_s4/model.zip
  sac@0: runs/bench/20261218-133733_level4-sac_s0/model.zip
  sac@1: runs/bench/20261218-135343_level4-sac_s1/model.zip
  sac@2: runs/bench/20261218-135845_level4-sac_s2/model.zip
