#!/usr/bin/env python3
"""Does `kcacc report`'s rule for a difference of means keep its 5 % under a floor?

The report decides final success and AUC by Welch's t (the exact permutation test only when
neither arm has any spread). When one arm is 0 on every seed (a task never learned), Welch
treats that arm's mean as known. This simulates a null with a floor: both arms draw each
seed's value from one distribution, 0 with probability P(0), else uniform on [0, 1], and
counts how often the report's rule, and the exact permutation test alone, reject at 5 %.

    python3 scripts/sim_floor_null.py        # 3,000 draws per row, fixed seed
"""
import random, math, itertools
def t_sf(t, df):
    # survival of Student t by Simpson integration of the density from 0 to |t|
    t=abs(t); c=math.exp(math.lgamma((df+1)/2)-math.lgamma(df/2))/math.sqrt(df*math.pi)
    f=lambda x: c*(1+x*x/df)**(-(df+1)/2)
    n=400; h=t/n
    s=f(0)+f(t)+sum((4 if i%2 else 2)*f(i*h) for i in range(1,n))
    return 0.5-s*h/3
def welch_p(a,b):
    na,nb=len(a),len(b)
    ma,mb=sum(a)/na,sum(b)/nb
    va=sum((x-ma)**2 for x in a)/(na-1); vb=sum((x-mb)**2 for x in b)/(nb-1)
    if va==0 and vb==0: return None
    se=math.sqrt(va/na+vb/nb)
    df=(va/na+vb/nb)**2/((va/na)**2/(na-1)+(vb/nb)**2/(nb-1))
    return 2*t_sf((ma-mb)/se,df)
def perm_p(a,b):
    pooled=a+b; n=len(pooled); na=len(a); tot=sum(pooled)
    obs=abs(sum(a)/na-(tot-sum(a))/(n-na)); ext=allc=0
    for c in itertools.combinations(range(n),na):
        s=sum(pooled[i] for i in c); allc+=1
        if abs(s/na-(tot-s)/(n-na))>=obs-1e-12: ext+=1
    return ext/allc
random.seed(1)
for n in [3,5]:
  for p0 in [0.5,0.7,0.8,0.9]:
    rej=rejperm=0; N=3000; onec=0
    for _ in range(N):
        draw=lambda: 0.0 if random.random()<p0 else random.random()
        a=[draw() for _ in range(n)]; b=[draw() for _ in range(n)]
        p=welch_p(a,b)
        if p is None: p=perm_p(a,b)
        rej+= p<0.05
        rejperm += perm_p(a,b)<0.05
        onec += (len(set(a))==1) != (len(set(b))==1)
    print(f"n={n} P(0)={p0}: report rule rejects {rej/N:.3f}, exact permutation {rejperm/N:.3f}; one arm constant {onec/N:.2f}")
